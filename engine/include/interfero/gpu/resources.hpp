#pragma once
// RAII owners for the Vulkan objects the engine creates. Move-only; destruction never throws.

#include <vulkan/vulkan.h>

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <span>
#include <utility>

#include <interfero/core/error.hpp>

namespace interfero::gpu {

class Context;

// Bytes of device memory held by every live Buffer and Image of the process (the engine's own
// count; on a CPU device this memory is host memory).
uint64_t device_memory_in_use();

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
  Buffer(Buffer&& o) noexcept { swap(o); }
  Buffer& operator=(Buffer&& o) noexcept {
    Buffer tmp(std::move(o));
    swap(tmp);
    return *this;
  }
  Buffer(const Buffer&) = delete;
  Buffer& operator=(const Buffer&) = delete;

  VkBuffer handle() const { return buffer_; }
  VkDeviceSize size() const { return size_; }
  void* mapped() const { return mapped_; }
  explicit operator bool() const { return buffer_ != VK_NULL_HANDLE; }

 private:
  void swap(Buffer& o) noexcept {
    std::swap(device_, o.device_);
    std::swap(buffer_, o.buffer_);
    std::swap(memory_, o.memory_);
    std::swap(size_, o.size_);
    std::swap(mapped_, o.mapped_);
    std::swap(host_, o.host_);
    std::swap(host_bytes_, o.host_bytes_);
    std::swap(memory_bytes_, o.memory_bytes_);
    std::swap(counted_, o.counted_);
  }
  VkDevice device_ = VK_NULL_HANDLE;
  VkBuffer buffer_ = VK_NULL_HANDLE;
  VkDeviceMemory memory_ = VK_NULL_HANDLE;
  VkDeviceSize size_ = 0;
  void* mapped_ = nullptr;
  void* host_ = nullptr;  // the engine's own mapping behind imported memory (gpu/host_memory.hpp)
  size_t host_bytes_ = 0;
  uint64_t memory_bytes_ = 0;  // counted in device_memory_in_use() and its context's memory_in_use()
  std::atomic<uint64_t>* counted_ = nullptr;  // the context's count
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
  Image(Image&& o) noexcept { swap(o); }
  Image& operator=(Image&& o) noexcept {
    Image tmp(std::move(o));
    swap(tmp);
    return *this;
  }
  Image(const Image&) = delete;
  Image& operator=(const Image&) = delete;

  VkImage handle() const { return image_; }
  VkImageView view() const { return view_; }
  const ImageDesc& desc() const { return desc_; }
  VkImageLayout layout() const { return layout_; }
  explicit operator bool() const { return image_ != VK_NULL_HANDLE; }

  // Records a barrier moving the whole image to `layout`, ordering all prior work before later work.
  void transition(VkCommandBuffer cb, VkImageLayout layout);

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
  void swap(Image& o) noexcept {
    std::swap(device_, o.device_);
    std::swap(image_, o.image_);
    std::swap(memory_, o.memory_);
    std::swap(view_, o.view_);
    std::swap(desc_, o.desc_);
    std::swap(layout_, o.layout_);
    std::swap(host_, o.host_);
    std::swap(host_bytes_, o.host_bytes_);
    std::swap(memory_bytes_, o.memory_bytes_);
    std::swap(counted_, o.counted_);
  }
  VkDevice device_ = VK_NULL_HANDLE;
  VkImage image_ = VK_NULL_HANDLE;
  VkDeviceMemory memory_ = VK_NULL_HANDLE;
  VkImageView view_ = VK_NULL_HANDLE;
  ImageDesc desc_{};
  VkImageLayout layout_ = VK_IMAGE_LAYOUT_UNDEFINED;
  void* host_ = nullptr;  // as in Buffer
  size_t host_bytes_ = 0;
  uint64_t memory_bytes_ = 0;
  std::atomic<uint64_t>* counted_ = nullptr;
};

class Sampler {
 public:
  Sampler() = default;
  // Linear or nearest filtering, clamp to edge on every axis, unnormalised = false.
  static Result<Sampler> create(Context& ctx, VkFilter filter);
  ~Sampler();
  Sampler(Sampler&& o) noexcept { std::swap(device_, o.device_), std::swap(sampler_, o.sampler_); }
  Sampler& operator=(Sampler&& o) noexcept {
    Sampler tmp(std::move(o));
    std::swap(device_, tmp.device_);
    std::swap(sampler_, tmp.sampler_);
    return *this;
  }
  Sampler(const Sampler&) = delete;
  Sampler& operator=(const Sampler&) = delete;
  VkSampler handle() const { return sampler_; }

 private:
  VkDevice device_ = VK_NULL_HANDLE;
  VkSampler sampler_ = VK_NULL_HANDLE;
};

}  // namespace interfero::gpu
