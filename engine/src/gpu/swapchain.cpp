#include <interfero/gpu/swapchain.hpp>

#include <interfero/gpu/commands.hpp>
#include <interfero/gpu/context.hpp>
#include <interfero/gpu/vk_check.hpp>

#include <algorithm>

namespace interfero::gpu {

namespace {

// What touches an image in `layout`: the stage and accesses before a barrier out of it (`after`
// false) or after a barrier into it. An image acquired (UNDEFINED) is first used by the transfers
// its semaphore's wait holds back.
std::pair<VkPipelineStageFlags, VkAccessFlags> scope(VkImageLayout layout, bool into) {
  switch (layout) {
    case VK_IMAGE_LAYOUT_UNDEFINED: return {VK_PIPELINE_STAGE_TRANSFER_BIT, 0};
    case VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL: return {VK_PIPELINE_STAGE_TRANSFER_BIT, VK_ACCESS_TRANSFER_WRITE_BIT};
    case VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL: return {VK_PIPELINE_STAGE_TRANSFER_BIT, VK_ACCESS_TRANSFER_READ_BIT};
    case VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL:
      return {VK_PIPELINE_STAGE_COLOR_ATTACHMENT_OUTPUT_BIT,
              VK_ACCESS_COLOR_ATTACHMENT_READ_BIT | VK_ACCESS_COLOR_ATTACHMENT_WRITE_BIT};
    case VK_IMAGE_LAYOUT_PRESENT_SRC_KHR:
      // (left by a render pass's writes; presenting reads it outside any stage)
      return into ? std::pair<VkPipelineStageFlags, VkAccessFlags>{VK_PIPELINE_STAGE_BOTTOM_OF_PIPE_BIT, 0}
                  : std::pair<VkPipelineStageFlags, VkAccessFlags>{VK_PIPELINE_STAGE_COLOR_ATTACHMENT_OUTPUT_BIT,
                                                                   VK_ACCESS_COLOR_ATTACHMENT_WRITE_BIT};
    default: return {VK_PIPELINE_STAGE_ALL_COMMANDS_BIT, VK_ACCESS_MEMORY_READ_BIT | VK_ACCESS_MEMORY_WRITE_BIT};
  }
}

}  // namespace

Result<std::unique_ptr<Swapchain>> Swapchain::create(Context& ctx) {
  std::unique_ptr<Swapchain> s(new Swapchain(ctx));
  s->dev_ = ctx.device();
  uint32_t nf = 0;
  vkGetPhysicalDeviceSurfaceFormatsKHR(ctx.physical_device(), ctx.surface(), &nf, nullptr);
  std::vector<VkSurfaceFormatKHR> formats(nf);
  vkGetPhysicalDeviceSurfaceFormatsKHR(ctx.physical_device(), ctx.surface(), &nf, formats.data());
  if (formats.empty()) return internal_error("the window surface offers no formats");
  s->format_ = formats[0].format;
  for (const auto& f : formats)
    if (f.format == VK_FORMAT_B8G8R8A8_UNORM || f.format == VK_FORMAT_R8G8B8A8_UNORM) s->format_ = f.format;
  VkSemaphoreCreateInfo sci{VK_STRUCTURE_TYPE_SEMAPHORE_CREATE_INFO};
  VkSemaphore a = VK_NULL_HANDLE, d = VK_NULL_HANDLE;
  IFO_VK_TRY(vkCreateSemaphore(s->dev_, &sci, nullptr, &a));
  s->acquired_ = {s->dev_, a};
  IFO_VK_TRY(vkCreateSemaphore(s->dev_, &sci, nullptr, &d));
  s->drawn_ = {s->dev_, d};
  VkFenceCreateInfo fci{VK_STRUCTURE_TYPE_FENCE_CREATE_INFO};
  VkFence f = VK_NULL_HANDLE;
  IFO_VK_TRY(vkCreateFence(s->dev_, &fci, nullptr, &f));
  s->fence_ = {s->dev_, f};
  return s;
}

Swapchain::~Swapchain() {
  if (dev_) vkDeviceWaitIdle(dev_);
}

Status Swapchain::make(VkExtent2D window) {
  VkSurfaceCapabilitiesKHR caps;
  IFO_VK_TRY(vkGetPhysicalDeviceSurfaceCapabilitiesKHR(ctx_.physical_device(), ctx_.surface(), &caps));
  extent_ = caps.currentExtent.width != UINT32_MAX ? caps.currentExtent : window;
  if (extent_.width == 0 || extent_.height == 0) return Ok{};  // minimised
  VkSwapchainCreateInfoKHR ci{VK_STRUCTURE_TYPE_SWAPCHAIN_CREATE_INFO_KHR};
  ci.surface = ctx_.surface();
  ci.minImageCount = std::max(2u, caps.minImageCount);
  if (caps.maxImageCount) ci.minImageCount = std::min(ci.minImageCount, caps.maxImageCount);
  ci.imageFormat = format_;
  ci.imageColorSpace = VK_COLOR_SPACE_SRGB_NONLINEAR_KHR;
  ci.imageExtent = extent_;
  ci.imageArrayLayers = 1;
  ci.imageUsage = VK_IMAGE_USAGE_COLOR_ATTACHMENT_BIT | VK_IMAGE_USAGE_TRANSFER_DST_BIT;
  can_read_back_ = (caps.supportedUsageFlags & VK_IMAGE_USAGE_TRANSFER_SRC_BIT) != 0;
  if (can_read_back_) ci.imageUsage |= VK_IMAGE_USAGE_TRANSFER_SRC_BIT;
  ci.imageSharingMode = VK_SHARING_MODE_EXCLUSIVE;
  ci.preTransform = caps.currentTransform;
  ci.compositeAlpha = VK_COMPOSITE_ALPHA_OPAQUE_BIT_KHR;
  ci.presentMode = VK_PRESENT_MODE_FIFO_KHR;  // always available
  ci.clipped = VK_TRUE;
  VkSwapchainKHR sc = VK_NULL_HANDLE;
  IFO_VK_TRY(vkCreateSwapchainKHR(dev_, &ci, nullptr, &sc));
  swapchain_ = {dev_, sc};
  uint32_t n = 0;
  vkGetSwapchainImagesKHR(dev_, sc, &n, nullptr);
  images_.resize(n);
  vkGetSwapchainImagesKHR(dev_, sc, &n, images_.data());
  layouts_.assign(n, VK_IMAGE_LAYOUT_UNDEFINED);
  for (VkImage im : images_) {
    IFO_TRY(v, create_color_view(dev_, im, VK_IMAGE_VIEW_TYPE_2D, format_));
    views_.emplace_back(dev_, v);
  }
  return Ok{};
}

void Swapchain::drop() {
  if (!dev_) return;
  vkDeviceWaitIdle(dev_);
  views_.clear();
  images_.clear();
  layouts_.clear();
  swapchain_.reset();
}

Result<std::optional<uint32_t>> Swapchain::acquire() {
  uint32_t index = 0;
  const VkResult r = vkAcquireNextImageKHR(dev_, swapchain_.get(), UINT64_MAX, acquired_.get(), VK_NULL_HANDLE, &index);
  if (r == VK_ERROR_OUT_OF_DATE_KHR) return std::optional<uint32_t>();
  if (r != VK_SUCCESS && r != VK_SUBOPTIMAL_KHR) IFO_VK_TRY(r);
  // (an acquired image's contents are not kept: it starts UNDEFINED)
  layouts_[index] = VK_IMAGE_LAYOUT_UNDEFINED;
  return std::optional<uint32_t>(index);
}

void Swapchain::transition(VkCommandBuffer cb, uint32_t index, VkImageLayout layout) {
  const auto [src_stage, src_access] = scope(layouts_[index], false);
  const auto [dst_stage, dst_access] = scope(layout, true);
  VkImageMemoryBarrier b{VK_STRUCTURE_TYPE_IMAGE_MEMORY_BARRIER};
  b.srcAccessMask = src_access;
  b.dstAccessMask = dst_access;
  b.oldLayout = layouts_[index];
  b.newLayout = layout;
  b.srcQueueFamilyIndex = b.dstQueueFamilyIndex = VK_QUEUE_FAMILY_IGNORED;
  b.image = images_[index];
  b.subresourceRange = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 1, 0, 1};
  count_barrier();
  vkCmdPipelineBarrier(cb, src_stage, dst_stage, 0, 0, nullptr, 0, nullptr, 1, &b);
  layouts_[index] = layout;
}

void Swapchain::clear(VkCommandBuffer cb, uint32_t index, const std::array<float, 4>& rgba) {
  transition(cb, index, VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL);
  const VkClearColorValue c{{rgba[0], rgba[1], rgba[2], rgba[3]}};
  const VkImageSubresourceRange range{VK_IMAGE_ASPECT_COLOR_BIT, 0, 1, 0, 1};
  vkCmdClearColorImage(cb, images_[index], VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL, &c, 1, &range);
}

void Swapchain::blit(VkCommandBuffer cb, uint32_t index, Image& src, VkRect2D area) {
  // (after a clear: a write after a write, ordered all the same)
  transition(cb, index, VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL);
  VkImageBlit blit{};
  blit.srcSubresource = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 0, 1};
  blit.srcOffsets[1] = {int32_t(src.desc().width), int32_t(src.desc().height), 1};
  blit.dstSubresource = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 0, 1};
  blit.dstOffsets[0] = {area.offset.x, area.offset.y, 0};
  blit.dstOffsets[1] = {area.offset.x + int32_t(area.extent.width), area.offset.y + int32_t(area.extent.height), 1};
  vkCmdBlitImage(cb, src.handle(), VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL, images_[index], VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL,
                 1, &blit, VK_FILTER_LINEAR);
}

void Swapchain::read_back(VkCommandBuffer cb, uint32_t index, VkRect2D rect, const Buffer& out) {
  transition(cb, index, VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL);
  VkBufferImageCopy c{};
  c.imageSubresource = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 0, 1};
  c.imageOffset = {rect.offset.x, rect.offset.y, 0};
  c.imageExtent = {rect.extent.width, rect.extent.height, 1};
  vkCmdCopyImageToBuffer(cb, images_[index], VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL, out.handle(), 1, &c);
}

Result<bool> Swapchain::submit_and_present(VkCommandBuffer cb, uint32_t index) {
  if (layouts_[index] != VK_IMAGE_LAYOUT_PRESENT_SRC_KHR) transition(cb, index, VK_IMAGE_LAYOUT_PRESENT_SRC_KHR);
  // Until the submission the command buffer is released on a refusal (as Context does).
  auto refused = [&](VkResult res) {
    ctx_.free_commands(cb);
    return res;
  };
  if (VkResult e = vkEndCommandBuffer(cb); e != VK_SUCCESS) IFO_VK_TRY(refused(e));
  const VkPipelineStageFlags wait_stage = VK_PIPELINE_STAGE_TRANSFER_BIT;
  VkSubmitInfo si{VK_STRUCTURE_TYPE_SUBMIT_INFO};
  si.waitSemaphoreCount = 1;
  si.pWaitSemaphores = acquired_.ptr();
  si.pWaitDstStageMask = &wait_stage;
  si.commandBufferCount = 1;
  si.pCommandBuffers = &cb;
  si.signalSemaphoreCount = 1;
  si.pSignalSemaphores = drawn_.ptr();
  if (VkResult e = vkQueueSubmit(ctx_.queue(), 1, &si, fence_.get()); e != VK_SUCCESS) IFO_VK_TRY(refused(e));
  VkPresentInfoKHR pi{VK_STRUCTURE_TYPE_PRESENT_INFO_KHR};
  pi.waitSemaphoreCount = 1;
  pi.pWaitSemaphores = drawn_.ptr();
  pi.swapchainCount = 1;
  pi.pSwapchains = swapchain_.ptr();
  pi.pImageIndices = &index;
  const VkResult r = vkQueuePresentKHR(ctx_.queue(), &pi);
  IFO_VK_TRY(vkWaitForFences(dev_, 1, fence_.ptr(), VK_TRUE, UINT64_MAX));
  IFO_VK_TRY(vkResetFences(dev_, 1, fence_.ptr()));
  ctx_.free_commands(cb);
  return r == VK_ERROR_OUT_OF_DATE_KHR || r == VK_SUBOPTIMAL_KHR;
}

}  // namespace interfero::gpu
