#pragma once
// RAII owners for the Vulkan objects the engine creates. Move-only; destruction never throws.

#include <vulkan/vulkan.h>

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <span>
#include <utility>

#include <interfero/core/error.hpp>
#include <interfero/gpu/moved.hpp>

namespace interfero::gpu {

class Context;

// Bytes of device memory held by every live Buffer and Image of the process (the engine's own
// count; on a CPU device this memory is host memory).
uint64_t device_memory_in_use();

namespace detail {
// A Buffer's or Image's memory: allocated, or imported host memory (gpu/host_memory.hpp), counted in
// device_memory_in_use() and its context's memory_in_use() while it lives. resources.cpp makes it.
struct DeviceMemory {
  DeviceMemory() = default;
  DeviceMemory(DeviceMemory&&) noexcept = default;
  DeviceMemory& operator=(DeviceMemory&& o) noexcept { return replace(*this, std::move(o)); }
  ~DeviceMemory();
  Moved<VkDevice> device;
  Moved<VkDeviceMemory> memory;
  Moved<void*> host;  // the engine's own mapping behind imported memory
  size_t host_bytes = 0;
  uint64_t bytes = 0;                         // counted
  Moved<std::atomic<uint64_t>*> counted;      // the context's count
};
}  // namespace detail

// A VkBuffer with its own memory. Host-visible buffers stay mapped for their lifetime.
class Buffer {
 public:
  Buffer() = default;
  // An internal error when the device refuses (its memory, or the context's memory limit).
  static Result<Buffer> create(Context& ctx, VkDeviceSize size, VkBufferUsageFlags usage, bool host_visible);
  // A buffer over `size` bytes the caller owns at `data` (imported host memory, no copy), for as
  // long as the buffer lives; an empty Buffer when the device cannot import it (not a CPU device,
  // or `data` not aligned to the device's import alignment). The memory past `size` up to that
  // alignment is part of the same page, so the import never reaches beyond what is mapped.
  static Buffer wrap_host(Context& ctx, const void* data, VkDeviceSize size, VkBufferUsageFlags usage);
  ~Buffer();
  Buffer(Buffer&&) noexcept = default;
  Buffer& operator=(Buffer&& o) noexcept { return replace(*this, std::move(o)); }
  Buffer(const Buffer&) = delete;
  Buffer& operator=(const Buffer&) = delete;

  VkBuffer handle() const { return buffer_; }
  VkDeviceSize size() const { return size_; }
  void* mapped() const { return mapped_; }
  explicit operator bool() const { return buffer_ != VK_NULL_HANDLE; }

 private:
  Moved<VkDevice> device_;
  Moved<VkBuffer> buffer_;
  VkDeviceSize size_ = 0;
  Moved<void*> mapped_;
  detail::DeviceMemory memory_;  // (freed after the destructor's body destroyed the buffer)
};

struct ImageDesc {
  VkImageType type = VK_IMAGE_TYPE_2D;
  VkFormat format = VK_FORMAT_R32G32B32A32_SFLOAT;
  uint32_t width = 1, height = 1, depth = 1;
  VkImageUsageFlags usage = 0;
};

// A colour view of one mip level and layer of `image` (the caller owns it): gpu::Image's own view
// and the viewer's swapchain images share it.
Result<VkImageView> create_color_view(VkDevice device, VkImage image, VkImageViewType type, VkFormat format);

// A device-local image with one mip level and one view. Tracks its current layout so that
// passes can transition it without the caller remembering.
class Image {
 public:
  Image() = default;
  static Result<Image> create(Context& ctx, const ImageDesc& desc);  // as Buffer::create
  ~Image();
  Image(Image&&) noexcept = default;
  Image& operator=(Image&& o) noexcept { return replace(*this, std::move(o)); }
  Image(const Image&) = delete;
  Image& operator=(const Image&) = delete;

  VkImage handle() const { return image_; }
  VkImageView view() const { return view_; }
  const ImageDesc& desc() const { return desc_; }
  VkImageLayout layout() const { return layout_; }
  explicit operator bool() const { return image_ != VK_NULL_HANDLE; }

  // Records a barrier moving the whole image to `layout`, ordering all prior work before later work.
  void transition(VkCommandBuffer cb, VkImageLayout layout);
  // The same for every image of `images` not yet in `layout`, in one barrier (none when all are).
  static void transition_all(VkCommandBuffer cb, std::span<Image* const> images, VkImageLayout layout);

  // Blocking helpers for uploads and readback through a staging buffer (whole image).
  // (An error leaves the image's contents undefined.)
  Status upload(Context& ctx, std::span<const std::byte> bytes, VkImageLayout final_layout);
  // The same from a staging buffer the caller keeps (and has filled): no allocation per upload.
  Status upload_from(Context& ctx, const Buffer& staging, VkImageLayout final_layout);
  // Slices [z0, z0 + depth) of a 3-D image from `bytes` (those slices' texels, tightly packed); the
  // slices already uploaded keep their texels.
  Status upload_slices(Context& ctx, std::span<const std::byte> bytes, uint32_t z0, uint32_t depth,
                       VkImageLayout final_layout);
  Status readback(Context& ctx, std::span<std::byte> out);
  static uint32_t texel_size(VkFormat f);

 private:
  Moved<VkDevice> device_;
  Moved<VkImage> image_;
  Moved<VkImageView> view_;
  ImageDesc desc_{};
  VkImageLayout layout_ = VK_IMAGE_LAYOUT_UNDEFINED;
  detail::DeviceMemory memory_;  // (as in Buffer)
};

class Sampler {
 public:
  Sampler() = default;
  // Linear or nearest filtering, clamp to edge on every axis, unnormalised = false.
  static Result<Sampler> create(Context& ctx, VkFilter filter);
  ~Sampler();
  Sampler(Sampler&&) noexcept = default;
  Sampler& operator=(Sampler&& o) noexcept { return replace(*this, std::move(o)); }
  Sampler(const Sampler&) = delete;
  Sampler& operator=(const Sampler&) = delete;
  VkSampler handle() const { return sampler_; }

 private:
  Moved<VkDevice> device_;
  Moved<VkSampler> sampler_;
};

}  // namespace interfero::gpu
