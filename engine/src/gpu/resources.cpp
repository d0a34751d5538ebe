#include <interfero/gpu/resources.hpp>

#include <interfero/gpu/commands.hpp>

#include <interfero/gpu/context.hpp>
#include <interfero/gpu/vk_check.hpp>

#include "host_memory.hpp"

#include <algorithm>
#include <atomic>
#include <cstring>
#include <vector>

namespace interfero::gpu {

namespace {
// Bytes of device memory that live Buffers and Images hold (imported host memory included).
std::atomic<uint64_t> g_device_bytes{0};
}  // namespace

uint64_t device_memory_in_use() { return g_device_bytes.load(std::memory_order_relaxed); }

namespace {
// Adds an allocation to the process's and the context's counts (its destructor takes it off).
void count(Context& ctx, uint64_t bytes, detail::DeviceMemory& dm) {
  dm.bytes = bytes;
  dm.counted = &ctx.memory_counter();
  g_device_bytes += bytes;
  *dm.counted.get() += bytes;
}

// The context's memory limit (ContextOptions::memory_limit) as the driver's own refusal would be:
// an error value naming what was asked.
Status within_limit(const Context& ctx, uint64_t bytes, const char* what) {
  const uint64_t limit = ctx.memory_limit(), used = ctx.memory_in_use();
  if (limit == 0 || used + bytes <= limit) return Ok{};
  return internal_error(fmt::format("out of device memory: {} MiB for {} would take the device past its limit of {} MiB "
                                    "({} MiB in use)",
                                    (bytes + (1 << 20) - 1) >> 20, what, limit >> 20, used >> 20));
}

// A resource's memory: imported host memory where asked and the device takes it (`host` then points
// at it), else allocated of a type with `props`; counted from then on. `what` names the resource in
// an error.
Result<detail::DeviceMemory> allocate_or_import(Context& ctx, const VkMemoryRequirements& req, VkMemoryPropertyFlags props,
                                                bool import, const std::string& what) {
  IFO_TRY_STATUS(within_limit(ctx, req.size, what.c_str()));
  detail::DeviceMemory dm;
  dm.device = ctx.device();
  detail::HostMapping m;
  if (import && detail::allocate_imported(ctx, req, props, *dm.memory.out(), m)) {
    dm.host = m.ptr;
    dm.host_bytes = m.bytes;
  } else {
    VkMemoryAllocateInfo ai{VK_STRUCTURE_TYPE_MEMORY_ALLOCATE_INFO};
    ai.allocationSize = req.size;
    const std::optional<uint32_t> type = ctx.find_memory_type(req.memoryTypeBits, props);
    if (!type) return internal_error(fmt::format("no Vulkan memory type for {} with the required properties", what));
    ai.memoryTypeIndex = *type;
    if (VkResult r = vkAllocateMemory(ctx.device(), &ai, nullptr, dm.memory.out()); r != VK_SUCCESS)
      return internal_error(fmt::format("cannot allocate {} MiB of device memory for {}: {}",
                                        (req.size + (1 << 20) - 1) >> 20, what, vk_result_name(r)));
  }
  count(ctx, dm.host ? dm.host_bytes : req.size, dm);
  return dm;
}

}  // namespace

Result<Buffer> Buffer::create(Context& ctx, VkDeviceSize size, VkBufferUsageFlags usage, bool host_visible) {
  Buffer b;
  b.device_ = ctx.device();
  b.size_ = size;
  VkBufferCreateInfo ci{VK_STRUCTURE_TYPE_BUFFER_CREATE_INFO};
  ci.size = size;
  ci.usage = usage;
  ci.sharingMode = VK_SHARING_MODE_EXCLUSIVE;
  VkExternalMemoryBufferCreateInfo ext{VK_STRUCTURE_TYPE_EXTERNAL_MEMORY_BUFFER_CREATE_INFO};
  ext.handleTypes = detail::kHostHandle;
  const bool import = detail::import_wanted(ctx, size);
  if (import) ci.pNext = &ext;
  IFO_VK_TRY(vkCreateBuffer(b.device_, &ci, nullptr, b.buffer_.out()));
  VkMemoryRequirements req;
  vkGetBufferMemoryRequirements(b.device_, b.buffer_, &req);
  const VkMemoryPropertyFlags props = host_visible
                                          ? (VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT | VK_MEMORY_PROPERTY_HOST_COHERENT_BIT)
                                          : VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT;
  IFO_TRY(memory, allocate_or_import(ctx, req, props, import, "a buffer"));
  b.memory_ = std::move(memory);
  IFO_VK_TRY(vkBindBufferMemory(b.device_, b.buffer_, b.memory_.memory, 0));
  if (host_visible) IFO_VK_TRY(vkMapMemory(b.device_, b.memory_.memory, 0, VK_WHOLE_SIZE, 0, b.mapped_.out()));
  return b;
}

Buffer Buffer::wrap_host(Context& ctx, const void* data, VkDeviceSize size, VkBufferUsageFlags usage) {
  const VkDeviceSize align = ctx.host_import_alignment();
  if (!detail::import_wanted(ctx, size) || align == 0 || reinterpret_cast<uintptr_t>(data) % align != 0) return {};
  void* ptr = const_cast<void*>(data);  // (the device only reads it: a transfer source)
  VkMemoryHostPointerPropertiesEXT hp{VK_STRUCTURE_TYPE_MEMORY_HOST_POINTER_PROPERTIES_EXT};
  if (ctx.host_pointer_properties()(ctx.device(), detail::kHostHandle, ptr, &hp) != VK_SUCCESS) return {};
  Buffer b;
  b.device_ = ctx.device();
  b.size_ = size;
  VkExternalMemoryBufferCreateInfo ext{VK_STRUCTURE_TYPE_EXTERNAL_MEMORY_BUFFER_CREATE_INFO};
  ext.handleTypes = detail::kHostHandle;
  VkBufferCreateInfo ci{VK_STRUCTURE_TYPE_BUFFER_CREATE_INFO};
  ci.pNext = &ext;
  ci.size = size;
  ci.usage = usage;
  ci.sharingMode = VK_SHARING_MODE_EXCLUSIVE;
  // (Any refusal here is an empty Buffer: the caller then stages the bytes as it would without import.)
  if (vkCreateBuffer(b.device_, &ci, nullptr, b.buffer_.out()) != VK_SUCCESS) return {};
  VkMemoryRequirements req;
  vkGetBufferMemoryRequirements(b.device_, b.buffer_, &req);
  VkImportMemoryHostPointerInfoEXT imp{VK_STRUCTURE_TYPE_IMPORT_MEMORY_HOST_POINTER_INFO_EXT};
  imp.handleType = detail::kHostHandle;
  imp.pHostPointer = ptr;
  VkMemoryAllocateInfo ai{VK_STRUCTURE_TYPE_MEMORY_ALLOCATE_INFO};
  ai.pNext = &imp;
  ai.allocationSize = (std::max(size, req.size) + align - 1) / align * align;
  const uint32_t bits = req.memoryTypeBits & hp.memoryTypeBits;
  const std::optional<uint32_t> type = ctx.find_memory_type(bits, VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT);
  if (!type) return {};
  ai.memoryTypeIndex = *type;
  if (!within_limit(ctx, ai.allocationSize, "imported host memory").ok()) return {};
  b.memory_.device = ctx.device();
  if (vkAllocateMemory(b.device_, &ai, nullptr, b.memory_.memory.out()) != VK_SUCCESS) return {};
  count(ctx, ai.allocationSize, b.memory_);
  if (vkBindBufferMemory(b.device_, b.buffer_, b.memory_.memory, 0) != VK_SUCCESS) return {};
  return b;
}

detail::DeviceMemory::~DeviceMemory() {
  if (!device) return;
  if (memory) vkFreeMemory(device, memory, nullptr);  // unmaps implicitly
  g_device_bytes -= bytes;
  if (counted) *counted.get() -= bytes;
  detail::HostMapping{host, host_bytes}.release();
}

Buffer::~Buffer() {
  if (device_ && buffer_) vkDestroyBuffer(device_, buffer_, nullptr);  // (its memory_ goes after)
}

uint32_t Image::texel_size(VkFormat f) {
  switch (f) {
    case VK_FORMAT_R8_UNORM:
    case VK_FORMAT_R8_UINT: return 1;
    case VK_FORMAT_R16_UNORM: return 2;
    case VK_FORMAT_R32_SFLOAT: return 4;
    case VK_FORMAT_R32G32_SFLOAT: return 8;
    case VK_FORMAT_R8G8B8A8_UNORM: return 4;
    case VK_FORMAT_R16G16B16A16_SFLOAT: return 8;
    case VK_FORMAT_R32G32B32A32_SFLOAT: return 16;
    default: IFO_CHECK(false, "texel_size: unsupported format {}", static_cast<int>(f));
  }
  return 0;
}

Result<Image> Image::create(Context& ctx, const ImageDesc& desc) {
  Image im;
  im.device_ = ctx.device();
  im.desc_ = desc;
  VkImageCreateInfo ci{VK_STRUCTURE_TYPE_IMAGE_CREATE_INFO};
  ci.imageType = desc.type;
  ci.format = desc.format;
  ci.extent = {desc.width, desc.height, desc.depth};
  ci.mipLevels = 1;
  ci.arrayLayers = 1;
  ci.samples = VK_SAMPLE_COUNT_1_BIT;
  ci.tiling = VK_IMAGE_TILING_OPTIMAL;
  ci.usage = desc.usage;
  ci.sharingMode = VK_SHARING_MODE_EXCLUSIVE;
  ci.initialLayout = VK_IMAGE_LAYOUT_UNDEFINED;
  // Large images on a CPU device live in imported huge-page memory, where the format allows it.
  VkExternalMemoryImageCreateInfo ext{VK_STRUCTURE_TYPE_EXTERNAL_MEMORY_IMAGE_CREATE_INFO};
  ext.handleTypes = detail::kHostHandle;
  const VkDeviceSize estimate = VkDeviceSize(desc.width) * desc.height * desc.depth * 16;  // at most 16 bytes a texel
  bool import = detail::import_wanted(ctx, estimate);
  if (import) {
    VkPhysicalDeviceExternalImageFormatInfo xi{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_EXTERNAL_IMAGE_FORMAT_INFO};
    xi.handleType = detail::kHostHandle;
    VkPhysicalDeviceImageFormatInfo2 fi{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_IMAGE_FORMAT_INFO_2};
    fi.pNext = &xi;
    fi.format = ci.format;
    fi.type = ci.imageType;
    fi.tiling = ci.tiling;
    fi.usage = ci.usage;
    VkExternalImageFormatProperties xp{VK_STRUCTURE_TYPE_EXTERNAL_IMAGE_FORMAT_PROPERTIES};
    VkImageFormatProperties2 fp{VK_STRUCTURE_TYPE_IMAGE_FORMAT_PROPERTIES_2};
    fp.pNext = &xp;
    import = vkGetPhysicalDeviceImageFormatProperties2(ctx.physical_device(), &fi, &fp) == VK_SUCCESS &&
             (xp.externalMemoryProperties.externalMemoryFeatures & VK_EXTERNAL_MEMORY_FEATURE_IMPORTABLE_BIT);
    if (import) ci.pNext = &ext;
  }
  if (VkResult r = vkCreateImage(im.device_, &ci, nullptr, im.image_.out()); r != VK_SUCCESS)
    return internal_error(fmt::format("cannot create a {}x{}x{} image: {}", desc.width, desc.height, desc.depth,
                                      vk_result_name(r)));
  VkMemoryRequirements req;
  vkGetImageMemoryRequirements(im.device_, im.image_, &req);
  IFO_TRY(memory, allocate_or_import(ctx, req, VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT, import && req.size >= detail::kImportThreshold,
                                      fmt::format("a {}x{}x{} image", desc.width, desc.height, desc.depth)));
  im.memory_ = std::move(memory);
  IFO_VK_TRY(vkBindImageMemory(im.device_, im.image_, im.memory_.memory, 0));
  IFO_TRY(view, create_color_view(im.device_, im.image_,
                                  desc.type == VK_IMAGE_TYPE_3D   ? VK_IMAGE_VIEW_TYPE_3D
                                  : desc.type == VK_IMAGE_TYPE_1D ? VK_IMAGE_VIEW_TYPE_1D
                                                                  : VK_IMAGE_VIEW_TYPE_2D,
                                  desc.format));
  im.view_ = view;
  return im;
}

Result<VkImageView> create_color_view(VkDevice device, VkImage image, VkImageViewType type, VkFormat format) {
  VkImageViewCreateInfo vi{VK_STRUCTURE_TYPE_IMAGE_VIEW_CREATE_INFO};
  vi.image = image;
  vi.viewType = type;
  vi.format = format;
  vi.subresourceRange = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 1, 0, 1};
  VkImageView view = VK_NULL_HANDLE;
  IFO_VK_TRY(vkCreateImageView(device, &vi, nullptr, &view));
  return view;
}

Image::~Image() {
  if (!device_) return;
  if (view_) vkDestroyImageView(device_, view_, nullptr);
  if (image_) vkDestroyImage(device_, image_, nullptr);  // (its memory_ goes after)
}

void Image::transition_all(VkCommandBuffer cb, std::span<Image* const> images, VkImageLayout layout) {
  std::vector<VkImageMemoryBarrier> barriers;
  for (Image* im : images) {
    if (im->layout_ == layout) continue;
    VkImageMemoryBarrier b{VK_STRUCTURE_TYPE_IMAGE_MEMORY_BARRIER};
    b.srcAccessMask = VK_ACCESS_MEMORY_WRITE_BIT;
    b.dstAccessMask = VK_ACCESS_MEMORY_READ_BIT | VK_ACCESS_MEMORY_WRITE_BIT;
    b.oldLayout = im->layout_;
    b.newLayout = layout;
    b.srcQueueFamilyIndex = b.dstQueueFamilyIndex = VK_QUEUE_FAMILY_IGNORED;
    b.image = im->image_;
    b.subresourceRange = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 1, 0, 1};
    barriers.push_back(b);
    im->layout_ = layout;
  }
  if (barriers.empty()) return;
  count_barrier();
  vkCmdPipelineBarrier(cb, VK_PIPELINE_STAGE_ALL_COMMANDS_BIT, VK_PIPELINE_STAGE_ALL_COMMANDS_BIT, 0, 0, nullptr, 0,
                       nullptr, uint32_t(barriers.size()), barriers.data());
}

void Image::transition(VkCommandBuffer cb, VkImageLayout layout) {
  VkImageMemoryBarrier b{VK_STRUCTURE_TYPE_IMAGE_MEMORY_BARRIER};
  b.srcAccessMask = VK_ACCESS_MEMORY_WRITE_BIT;
  b.dstAccessMask = VK_ACCESS_MEMORY_READ_BIT | VK_ACCESS_MEMORY_WRITE_BIT;
  b.oldLayout = layout_;
  b.newLayout = layout;
  b.srcQueueFamilyIndex = VK_QUEUE_FAMILY_IGNORED;
  b.dstQueueFamilyIndex = VK_QUEUE_FAMILY_IGNORED;
  b.image = image_;
  b.subresourceRange = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 1, 0, 1};
  count_barrier();
  vkCmdPipelineBarrier(cb, VK_PIPELINE_STAGE_ALL_COMMANDS_BIT, VK_PIPELINE_STAGE_ALL_COMMANDS_BIT, 0, 0, nullptr, 0,
                       nullptr, 1, &b);
  layout_ = layout;
}

Status Image::upload(Context& ctx, std::span<const std::byte> bytes, VkImageLayout final_layout) {
  const VkDeviceSize size = VkDeviceSize(desc_.width) * desc_.height * desc_.depth * texel_size(desc_.format);
  IFO_CHECK(bytes.size() == size, "image upload of {} bytes into an image of {}", bytes.size(), size);
  // The caller's bytes themselves when the device can read them (a CPU device): no staging copy.
  if (Buffer wrapped = Buffer::wrap_host(ctx, bytes.data(), size, VK_BUFFER_USAGE_TRANSFER_SRC_BIT))
    return upload_from(ctx, wrapped, final_layout);
  IFO_TRY(staging, Buffer::create(ctx, size, VK_BUFFER_USAGE_TRANSFER_SRC_BIT, true));
  std::memcpy(staging.mapped(), bytes.data(), size);
  return upload_from(ctx, staging, final_layout);
}

Status Image::upload_from(Context& ctx, const Buffer& staging, VkImageLayout final_layout) {
  const VkDeviceSize size = VkDeviceSize(desc_.width) * desc_.height * desc_.depth * texel_size(desc_.format);
  IFO_CHECK(staging.size() >= size, "image upload of {} bytes from a staging buffer of {}", size, staging.size());
  return ctx.submit_and_wait([&](VkCommandBuffer cb) {
    transition(cb, VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL);
    VkBufferImageCopy region{};
    region.imageSubresource = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 0, 1};
    region.imageExtent = {desc_.width, desc_.height, desc_.depth};
    vkCmdCopyBufferToImage(cb, staging.handle(), image_, VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL, 1, &region);
    transition(cb, final_layout);
  });
}

Status Image::upload_slices(Context& ctx, std::span<const std::byte> bytes, uint32_t z0, uint32_t depth,
                           VkImageLayout final_layout) {
  const VkDeviceSize size = VkDeviceSize(desc_.width) * desc_.height * depth * texel_size(desc_.format);
  IFO_CHECK(bytes.size() == size && z0 + depth <= desc_.depth, "slices {}..{} of {} bytes into an image of depth {}", z0,
            z0 + depth, bytes.size(), desc_.depth);
  Buffer wrapped = Buffer::wrap_host(ctx, bytes.data(), size, VK_BUFFER_USAGE_TRANSFER_SRC_BIT);
  Buffer staging;
  if (!wrapped) {
    IFO_TRY(made, Buffer::create(ctx, size, VK_BUFFER_USAGE_TRANSFER_SRC_BIT, true));
    staging = std::move(made);
    std::memcpy(staging.mapped(), bytes.data(), size);
  }
  const Buffer& from = wrapped ? wrapped : staging;
  return ctx.submit_and_wait([&](VkCommandBuffer cb) {
    // (from the layout it is in: only the first upload, from UNDEFINED, may discard texels, and it
    // writes none yet)
    transition(cb, VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL);
    VkBufferImageCopy region{};
    region.imageSubresource = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 0, 1};
    region.imageOffset = {0, 0, int32_t(z0)};
    region.imageExtent = {desc_.width, desc_.height, depth};
    vkCmdCopyBufferToImage(cb, from.handle(), image_, VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL, 1, &region);
    transition(cb, final_layout);
  });
}

Status Image::readback(Context& ctx, std::span<std::byte> out) {
  const VkDeviceSize size = VkDeviceSize(desc_.width) * desc_.height * desc_.depth * texel_size(desc_.format);
  IFO_CHECK(out.size() == size, "image readback of {} bytes from an image of {}", out.size(), size);
  IFO_TRY(staging, Buffer::create(ctx, size, VK_BUFFER_USAGE_TRANSFER_DST_BIT, true));
  const VkImageLayout before = layout_;
  IFO_TRY_STATUS(ctx.submit_and_wait([&](VkCommandBuffer cb) {
    transition(cb, VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL);
    VkBufferImageCopy region{};
    region.imageSubresource = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 0, 1};
    region.imageExtent = {desc_.width, desc_.height, desc_.depth};
    vkCmdCopyImageToBuffer(cb, image_, VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL, staging.handle(), 1, &region);
    if (before != VK_IMAGE_LAYOUT_UNDEFINED) transition(cb, before);
  }));
  std::memcpy(out.data(), staging.mapped(), size);
  return Ok{};
}

Result<Sampler> Sampler::create(Context& ctx, VkFilter filter) {
  Sampler s;
  s.device_ = ctx.device();
  VkSamplerCreateInfo ci{VK_STRUCTURE_TYPE_SAMPLER_CREATE_INFO};
  ci.magFilter = filter;
  ci.minFilter = filter;
  ci.mipmapMode = VK_SAMPLER_MIPMAP_MODE_NEAREST;
  ci.addressModeU = VK_SAMPLER_ADDRESS_MODE_CLAMP_TO_EDGE;
  ci.addressModeV = VK_SAMPLER_ADDRESS_MODE_CLAMP_TO_EDGE;
  ci.addressModeW = VK_SAMPLER_ADDRESS_MODE_CLAMP_TO_EDGE;
  ci.maxLod = 0.0f;
  IFO_VK_TRY(vkCreateSampler(s.device_, &ci, nullptr, s.sampler_.out()));
  return s;
}

Sampler::~Sampler() {
  if (device_ && sampler_) vkDestroySampler(device_, sampler_, nullptr);
}

}  // namespace interfero::gpu
