#include <interfero/gpu/commands.hpp>

namespace interfero::gpu {

namespace {
thread_local RecordedCounts counts;
}  // namespace

RecordedCounts recorded_counts() { return counts; }
void count_barrier() { ++counts.barriers; }
void count_dispatch() { ++counts.dispatches; }

void clear_for_compute(VkCommandBuffer cb, Image& image, const std::array<float, 4>& value) {
  const std::pair<Image*, std::array<float, 4>> one{&image, value};
  clear_for_compute(cb, std::span(&one, 1));
}

void clear_for_compute(VkCommandBuffer cb, std::span<const std::pair<Image*, std::array<float, 4>>> images) {
  if (images.empty()) return;
  const VkImageSubresourceRange range{VK_IMAGE_ASPECT_COLOR_BIT, 0, 1, 0, 1};
  for (const auto& [image, value] : images) {
    VkClearColorValue v{};
    for (int c = 0; c < 4; ++c) v.float32[c] = value[size_t(c)];
    vkCmdClearColorImage(cb, image->handle(), VK_IMAGE_LAYOUT_GENERAL, &v, 1, &range);
  }
  VkMemoryBarrier mb{VK_STRUCTURE_TYPE_MEMORY_BARRIER};
  mb.srcAccessMask = VK_ACCESS_TRANSFER_WRITE_BIT;
  mb.dstAccessMask = VK_ACCESS_SHADER_WRITE_BIT | VK_ACCESS_SHADER_READ_BIT;
  count_barrier();
  vkCmdPipelineBarrier(cb, VK_PIPELINE_STAGE_TRANSFER_BIT, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT, 0, 1, &mb, 0, nullptr, 0,
                       nullptr);
}

void compute_barrier(VkCommandBuffer cb) {
  VkMemoryBarrier mb{VK_STRUCTURE_TYPE_MEMORY_BARRIER};
  mb.srcAccessMask = VK_ACCESS_SHADER_WRITE_BIT;
  // (writes too: a brick's pass reads and rewrites what the previous brick's pass wrote)
  // (and a transfer's write after them: a clear of what a pass wrote)
  mb.dstAccessMask =
      VK_ACCESS_SHADER_READ_BIT | VK_ACCESS_SHADER_WRITE_BIT | VK_ACCESS_TRANSFER_READ_BIT | VK_ACCESS_TRANSFER_WRITE_BIT;
  ++counts.compute_barriers;
  count_barrier();
  vkCmdPipelineBarrier(cb, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT,
                       VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT | VK_PIPELINE_STAGE_TRANSFER_BIT, 0, 1, &mb, 0, nullptr, 0,
                       nullptr);
}

void blit_fill(VkCommandBuffer cb, Image& src, Image& dst, const std::array<int, 4>& rect) {
  // (the layouts a transfer wants; the transitions carry the barriers)
  src.transition(cb, VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL);
  dst.transition(cb, VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL);
  VkImageBlit region{};
  region.srcSubresource = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 0, 1};
  region.srcOffsets[1] = {1, 1, 1};
  region.dstSubresource = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 0, 1};
  region.dstOffsets[0] = {rect[0], rect[1], 0};
  region.dstOffsets[1] = {rect[2], rect[3], 1};
  vkCmdBlitImage(cb, src.handle(), VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL, dst.handle(), VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL, 1,
                 &region, VK_FILTER_NEAREST);
  dst.transition(cb, VK_IMAGE_LAYOUT_GENERAL);
}

bool can_blit(Context& ctx, VkFormat format) {
  VkFormatProperties props{};
  vkGetPhysicalDeviceFormatProperties(ctx.physical_device(), format, &props);
  const VkFormatFeatureFlags need = VK_FORMAT_FEATURE_BLIT_SRC_BIT | VK_FORMAT_FEATURE_BLIT_DST_BIT;
  return (props.optimalTilingFeatures & need) == need;
}

void copy_to_buffer(VkCommandBuffer cb, Image& image, const Buffer& buffer) {
  if (image.layout() != VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL) image.transition(cb, VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL);
  VkBufferImageCopy region{};
  region.imageSubresource = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 0, 1};
  region.imageExtent = {image.desc().width, image.desc().height, 1};
  vkCmdCopyImageToBuffer(cb, image.handle(), VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL, buffer.handle(), 1, &region);
}

void copy_image(VkCommandBuffer cb, const Image& src, const Image& dst) {
  VkImageCopy copy{};
  copy.srcSubresource = copy.dstSubresource = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 0, 1};
  copy.extent = {src.desc().width, src.desc().height, 1};
  vkCmdCopyImage(cb, src.handle(), VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL, dst.handle(), VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL, 1,
                 &copy);
}

void begin_render_pass(VkCommandBuffer cb, VkRenderPass pass, VkFramebuffer framebuffer, VkExtent2D extent) {
  VkRenderPassBeginInfo rb{VK_STRUCTURE_TYPE_RENDER_PASS_BEGIN_INFO};
  rb.renderPass = pass;
  rb.framebuffer = framebuffer;
  rb.renderArea.extent = extent;
  vkCmdBeginRenderPass(cb, &rb, VK_SUBPASS_CONTENTS_INLINE);
}

void end_render_pass(VkCommandBuffer cb) { vkCmdEndRenderPass(cb); }

void host_read_barrier(VkCommandBuffer cb) {
  VkMemoryBarrier mb{VK_STRUCTURE_TYPE_MEMORY_BARRIER};
  mb.srcAccessMask = VK_ACCESS_TRANSFER_WRITE_BIT;
  mb.dstAccessMask = VK_ACCESS_HOST_READ_BIT;
  count_barrier();
  vkCmdPipelineBarrier(cb, VK_PIPELINE_STAGE_TRANSFER_BIT, VK_PIPELINE_STAGE_HOST_BIT, 0, 1, &mb, 0, nullptr, 0, nullptr);
}

}  // namespace interfero::gpu
