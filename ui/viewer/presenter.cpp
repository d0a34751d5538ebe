#include "presenter.hpp"

#define GLFW_INCLUDE_VULKAN
#include <GLFW/glfw3.h>
#include <backends/imgui_impl_glfw.h>
#include <backends/imgui_impl_vulkan.h>
#include <imgui.h>

#include <interfero/gpu/vk_check.hpp>

#include <algorithm>

namespace interfero::ui {

Result<std::unique_ptr<Presenter>> Presenter::create(GLFWwindow* window, gpu::Context& ctx) {
  std::unique_ptr<Presenter> p(new Presenter(window, ctx));
  IFO_TRY_STATUS(p->init());
  return p;
}

Presenter::~Presenter() {
  if (dev_) vkDeviceWaitIdle(dev_);
  if (imgui_ready_) {
    ImGui_ImplVulkan_Shutdown();
    ImGui_ImplGlfw_Shutdown();
    ImGui::DestroyContext();
  }
}

Status Presenter::init() {
  dev_ = ctx_.device();
  uint32_t nf = 0;
  vkGetPhysicalDeviceSurfaceFormatsKHR(ctx_.physical_device(), ctx_.surface(), &nf, nullptr);
  std::vector<VkSurfaceFormatKHR> formats(nf);
  vkGetPhysicalDeviceSurfaceFormatsKHR(ctx_.physical_device(), ctx_.surface(), &nf, formats.data());
  if (formats.empty()) return internal_error("the window surface offers no formats");
  format_ = formats[0].format;
  for (const auto& f : formats)
    if (f.format == VK_FORMAT_B8G8R8A8_UNORM || f.format == VK_FORMAT_R8G8B8A8_UNORM) format_ = f.format;
  // Render pass for ImGui over the blitted frame (Dear ImGui 1.86's Vulkan backend needs one).
  VkAttachmentDescription att{};
  att.format = format_;
  att.samples = VK_SAMPLE_COUNT_1_BIT;
  att.loadOp = VK_ATTACHMENT_LOAD_OP_LOAD;
  att.storeOp = VK_ATTACHMENT_STORE_OP_STORE;
  att.stencilLoadOp = VK_ATTACHMENT_LOAD_OP_DONT_CARE;
  att.stencilStoreOp = VK_ATTACHMENT_STORE_OP_DONT_CARE;
  att.initialLayout = VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL;
  att.finalLayout = VK_IMAGE_LAYOUT_PRESENT_SRC_KHR;
  VkAttachmentReference ref{0, VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL};
  VkSubpassDescription sub{};
  sub.pipelineBindPoint = VK_PIPELINE_BIND_POINT_GRAPHICS;
  sub.colorAttachmentCount = 1;
  sub.pColorAttachments = &ref;
  VkSubpassDependency dep{};
  dep.srcSubpass = VK_SUBPASS_EXTERNAL;
  dep.dstSubpass = 0;
  dep.srcStageMask = VK_PIPELINE_STAGE_COLOR_ATTACHMENT_OUTPUT_BIT | VK_PIPELINE_STAGE_TRANSFER_BIT;
  dep.dstStageMask = VK_PIPELINE_STAGE_COLOR_ATTACHMENT_OUTPUT_BIT;
  dep.srcAccessMask = VK_ACCESS_TRANSFER_WRITE_BIT;
  dep.dstAccessMask = VK_ACCESS_COLOR_ATTACHMENT_READ_BIT | VK_ACCESS_COLOR_ATTACHMENT_WRITE_BIT;
  VkRenderPassCreateInfo rp{VK_STRUCTURE_TYPE_RENDER_PASS_CREATE_INFO};
  rp.attachmentCount = 1;
  rp.pAttachments = &att;
  rp.subpassCount = 1;
  rp.pSubpasses = &sub;
  rp.dependencyCount = 1;
  rp.pDependencies = &dep;
  VkRenderPass pass = VK_NULL_HANDLE;
  IFO_VK_TRY(vkCreateRenderPass(dev_, &rp, nullptr, &pass));
  render_pass_ = {dev_, pass};
  VkSemaphoreCreateInfo sci{VK_STRUCTURE_TYPE_SEMAPHORE_CREATE_INFO};
  VkSemaphore a = VK_NULL_HANDLE, d = VK_NULL_HANDLE;
  IFO_VK_TRY(vkCreateSemaphore(dev_, &sci, nullptr, &a));
  acquired_ = {dev_, a};
  IFO_VK_TRY(vkCreateSemaphore(dev_, &sci, nullptr, &d));
  drawn_ = {dev_, d};
  VkFenceCreateInfo fci{VK_STRUCTURE_TYPE_FENCE_CREATE_INFO};
  VkFence f = VK_NULL_HANDLE;
  IFO_VK_TRY(vkCreateFence(dev_, &fci, nullptr, &f));
  fence_ = {dev_, f};
  IFO_TRY_STATUS(make_swapchain());

  VkDescriptorPoolSize ps{VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER, 16};
  VkDescriptorPoolCreateInfo dp{VK_STRUCTURE_TYPE_DESCRIPTOR_POOL_CREATE_INFO};
  dp.flags = VK_DESCRIPTOR_POOL_CREATE_FREE_DESCRIPTOR_SET_BIT;
  dp.maxSets = 16;
  dp.poolSizeCount = 1;
  dp.pPoolSizes = &ps;
  VkDescriptorPool pool = VK_NULL_HANDLE;
  IFO_VK_TRY(vkCreateDescriptorPool(dev_, &dp, nullptr, &pool));
  imgui_pool_ = {dev_, pool};

  IMGUI_CHECKVERSION();
  ImGui::CreateContext();
  ImGui::GetIO().IniFilename = nullptr;  // no imgui.ini beside the user's files
  ImGui::StyleColorsDark();
  ImGui_ImplGlfw_InitForVulkan(window_, true);
  ImGui_ImplVulkan_InitInfo ii{};
  ii.Instance = ctx_.instance();
  ii.PhysicalDevice = ctx_.physical_device();
  ii.Device = dev_;
  ii.QueueFamily = ctx_.queue_family();
  ii.Queue = ctx_.queue();
  ii.DescriptorPool = imgui_pool_.get();
  ii.MinImageCount = 2;
  ii.ImageCount = uint32_t(std::max<size_t>(2, images_.size()));
  ii.MSAASamples = VK_SAMPLE_COUNT_1_BIT;
  ImGui_ImplVulkan_Init(&ii, render_pass_.get());
  imgui_ready_ = true;
  IFO_TRY_STATUS(ctx_.submit_and_wait([](VkCommandBuffer cb) { ImGui_ImplVulkan_CreateFontsTexture(cb); }));
  ImGui_ImplVulkan_DestroyFontUploadObjects();
  return Ok{};
}

Status Presenter::make_swapchain() {
  VkSurfaceCapabilitiesKHR caps;
  IFO_VK_TRY(vkGetPhysicalDeviceSurfaceCapabilitiesKHR(ctx_.physical_device(), ctx_.surface(), &caps));
  int fw = 0, fh = 0;
  glfwGetFramebufferSize(window_, &fw, &fh);
  extent_ = caps.currentExtent.width != UINT32_MAX ? caps.currentExtent : VkExtent2D{uint32_t(fw), uint32_t(fh)};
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
  // (read back too, where the surface allows it: `grab` writes the window as shown, panels included)
  can_grab_ = (caps.supportedUsageFlags & VK_IMAGE_USAGE_TRANSFER_SRC_BIT) != 0;
  if (can_grab_) ci.imageUsage |= VK_IMAGE_USAGE_TRANSFER_SRC_BIT;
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
  for (VkImage im : images_) {
    IFO_TRY(v, gpu::create_color_view(dev_, im, VK_IMAGE_VIEW_TYPE_2D, format_));
    views_.emplace_back(dev_, v);
    VkFramebufferCreateInfo fb{VK_STRUCTURE_TYPE_FRAMEBUFFER_CREATE_INFO};
    fb.renderPass = render_pass_.get();
    fb.attachmentCount = 1;
    fb.pAttachments = &v;
    fb.width = extent_.width;
    fb.height = extent_.height;
    fb.layers = 1;
    VkFramebuffer f = VK_NULL_HANDLE;
    IFO_VK_TRY(vkCreateFramebuffer(dev_, &fb, nullptr, &f));
    framebuffers_.emplace_back(dev_, f);
  }
  return Ok{};
}

void Presenter::drop_swapchain() {
  if (!dev_) return;
  vkDeviceWaitIdle(dev_);
  framebuffers_.clear();
  views_.clear();
  images_.clear();
  swapchain_.reset();
}

Result<bool> Presenter::follow_window() {
  int fw = 0, fh = 0;
  glfwGetFramebufferSize(window_, &fw, &fh);
  if (swapchain_ && uint32_t(fw) == extent_.width && uint32_t(fh) == extent_.height) return false;
  drop_swapchain();
  IFO_TRY_STATUS(make_swapchain());
  return true;
}

void Presenter::begin_ui() {
  ImGui_ImplVulkan_NewFrame();
  ImGui_ImplGlfw_NewFrame();
  ImGui::NewFrame();
}

Result<bool> Presenter::present(gpu::Image* frame, VkRect2D area, io::PngImage* grab, Grab what) {
  if (!swapchain_) return false;
  uint32_t index = 0;
  VkResult r = vkAcquireNextImageKHR(dev_, swapchain_.get(), UINT64_MAX, acquired_.get(), VK_NULL_HANDLE, &index);
  if (r == VK_ERROR_OUT_OF_DATE_KHR) {
    drop_swapchain();
    IFO_TRY_STATUS(make_swapchain());
    return true;
  }
  // What the frame needs is made before its commands are begun, so that a refusal leaves none behind.
  if (grab && !can_grab_) return input_error("this window system's swapchain cannot be read back (grab)");
  // (the area within the window: a frame's area follows the window's size a frame late)
  area.offset.x = std::clamp(area.offset.x, 0, int32_t(extent_.width));
  area.offset.y = std::clamp(area.offset.y, 0, int32_t(extent_.height));
  area.extent.width = std::min(area.extent.width, extent_.width - uint32_t(area.offset.x));
  area.extent.height = std::min(area.extent.height, extent_.height - uint32_t(area.offset.y));
  if (!frame || area.extent.width == 0 || area.extent.height == 0) what = Grab::Window;
  const VkRect2D grabbed_rect = what == Grab::Image ? area : VkRect2D{{0, 0}, extent_};
  gpu::Buffer grabbed;
  if (grab) {
    IFO_TRY(made, gpu::Buffer::create(ctx_, size_t(grabbed_rect.extent.width) * grabbed_rect.extent.height * 4,
                                      VK_BUFFER_USAGE_TRANSFER_DST_BIT, true));
    grabbed = std::move(made);
  }
  if (frame && wants_bgra()) {
    const auto& d = frame->desc();
    if (!bgra_ || bgra_.desc().width != d.width || bgra_.desc().height != d.height) {
      gpu::ImageDesc b;
      b.format = VK_FORMAT_B8G8R8A8_UNORM;
      b.width = d.width;
      b.height = d.height;
      // (sampled too: gpu::Image gives every image a view, which needs a viewable usage)
      b.usage = VK_IMAGE_USAGE_TRANSFER_DST_BIT | VK_IMAGE_USAGE_TRANSFER_SRC_BIT | VK_IMAGE_USAGE_SAMPLED_BIT;
      bgra_ = {};
      IFO_TRY(made, gpu::Image::create(ctx_, b));
      bgra_ = std::move(made);
    }
  }
  IFO_TRY(cb, ctx_.begin_commands());
  // The frame: the device's composite -> (scaled blit) -> swapchain image, then ImGui over it.
  if (frame) frame->transition(cb, VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL);
  if (frame && wants_bgra()) {
    // The texels as they are into an image of the window's format, so that the scaled blit below
    // converts nothing.
    const auto& d = frame->desc();
    bgra_.transition(cb, VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL);
    VkImageCopy copy{};
    copy.srcSubresource = copy.dstSubresource = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 0, 1};
    copy.extent = {d.width, d.height, 1};
    vkCmdCopyImage(cb, frame->handle(), VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL, bgra_.handle(),
                   VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL, 1, &copy);
    bgra_.transition(cb, VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL);
    frame = &bgra_;
  }
  VkImageMemoryBarrier to_dst{VK_STRUCTURE_TYPE_IMAGE_MEMORY_BARRIER};
  to_dst.srcAccessMask = 0;
  to_dst.dstAccessMask = VK_ACCESS_TRANSFER_WRITE_BIT;
  to_dst.oldLayout = VK_IMAGE_LAYOUT_UNDEFINED;
  to_dst.newLayout = VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL;
  to_dst.srcQueueFamilyIndex = to_dst.dstQueueFamilyIndex = VK_QUEUE_FAMILY_IGNORED;
  to_dst.image = images_[index];
  to_dst.subresourceRange = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 1, 0, 1};
  vkCmdPipelineBarrier(cb, VK_PIPELINE_STAGE_TOP_OF_PIPE_BIT, VK_PIPELINE_STAGE_TRANSFER_BIT, 0, 0, nullptr, 0, nullptr, 1,
                       &to_dst);
  // The whole window dark grey (under the panel, and around an image that has not yet followed a
  // resize), then the frame into its area.
  const VkClearColorValue grey{{0.08f, 0.08f, 0.1f, 1.0f}};
  const VkImageSubresourceRange range{VK_IMAGE_ASPECT_COLOR_BIT, 0, 1, 0, 1};
  vkCmdClearColorImage(cb, images_[index], VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL, &grey, 1, &range);
  VkImageMemoryBarrier transfer_to_transfer = to_dst;
  transfer_to_transfer.srcAccessMask = VK_ACCESS_TRANSFER_WRITE_BIT;
  transfer_to_transfer.oldLayout = VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL;
  if (frame && area.extent.width > 0 && area.extent.height > 0) {
    vkCmdPipelineBarrier(cb, VK_PIPELINE_STAGE_TRANSFER_BIT, VK_PIPELINE_STAGE_TRANSFER_BIT, 0, 0, nullptr, 0, nullptr, 1,
                         &transfer_to_transfer);
    VkImageBlit blit{};
    blit.srcSubresource = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 0, 1};
    blit.srcOffsets[1] = {int32_t(frame->desc().width), int32_t(frame->desc().height), 1};
    blit.dstSubresource = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 0, 1};
    blit.dstOffsets[0] = {area.offset.x, area.offset.y, 0};
    blit.dstOffsets[1] = {area.offset.x + int32_t(area.extent.width), area.offset.y + int32_t(area.extent.height), 1};
    vkCmdBlitImage(cb, frame->handle(), VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL, images_[index],
                   VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL, 1, &blit, VK_FILTER_LINEAR);
  }
  VkBufferImageCopy gc{};
  gc.imageSubresource = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 0, 1};
  gc.imageOffset = {grabbed_rect.offset.x, grabbed_rect.offset.y, 0};
  gc.imageExtent = {grabbed_rect.extent.width, grabbed_rect.extent.height, 1};
  VkImageLayout before_ui = VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL;
  if (grab && what == Grab::Image) {
    // The image area as blitted, before the panel and markers are drawn over it.
    VkImageMemoryBarrier b = to_dst;
    b.srcAccessMask = VK_ACCESS_TRANSFER_WRITE_BIT;
    b.dstAccessMask = VK_ACCESS_TRANSFER_READ_BIT;
    b.oldLayout = VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL;
    b.newLayout = VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL;
    vkCmdPipelineBarrier(cb, VK_PIPELINE_STAGE_TRANSFER_BIT, VK_PIPELINE_STAGE_TRANSFER_BIT, 0, 0, nullptr, 0, nullptr, 1, &b);
    vkCmdCopyImageToBuffer(cb, images_[index], VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL, grabbed.handle(), 1, &gc);
    before_ui = VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL;
  }
  VkImageMemoryBarrier to_att = to_dst;
  to_att.srcAccessMask = before_ui == VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL ? VK_ACCESS_TRANSFER_READ_BIT : VK_ACCESS_TRANSFER_WRITE_BIT;
  to_att.dstAccessMask = VK_ACCESS_COLOR_ATTACHMENT_READ_BIT | VK_ACCESS_COLOR_ATTACHMENT_WRITE_BIT;
  to_att.oldLayout = before_ui;
  to_att.newLayout = VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL;
  vkCmdPipelineBarrier(cb, VK_PIPELINE_STAGE_TRANSFER_BIT, VK_PIPELINE_STAGE_COLOR_ATTACHMENT_OUTPUT_BIT, 0, 0, nullptr,
                       0, nullptr, 1, &to_att);
  VkRenderPassBeginInfo rb{VK_STRUCTURE_TYPE_RENDER_PASS_BEGIN_INFO};
  rb.renderPass = render_pass_.get();
  rb.framebuffer = framebuffers_[index].get();
  rb.renderArea.extent = extent_;
  vkCmdBeginRenderPass(cb, &rb, VK_SUBPASS_CONTENTS_INLINE);
  ImGui_ImplVulkan_RenderDrawData(ImGui::GetDrawData(), cb);
  vkCmdEndRenderPass(cb);
  if (grab && what == Grab::Window) {
    VkImageMemoryBarrier b = to_dst;
    b.srcAccessMask = VK_ACCESS_COLOR_ATTACHMENT_WRITE_BIT;
    b.dstAccessMask = VK_ACCESS_TRANSFER_READ_BIT;
    b.oldLayout = VK_IMAGE_LAYOUT_PRESENT_SRC_KHR;
    b.newLayout = VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL;
    vkCmdPipelineBarrier(cb, VK_PIPELINE_STAGE_COLOR_ATTACHMENT_OUTPUT_BIT, VK_PIPELINE_STAGE_TRANSFER_BIT, 0, 0, nullptr,
                         0, nullptr, 1, &b);
    vkCmdCopyImageToBuffer(cb, images_[index], VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL, grabbed.handle(), 1, &gc);
    b.srcAccessMask = VK_ACCESS_TRANSFER_READ_BIT;
    b.dstAccessMask = 0;
    b.oldLayout = VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL;
    b.newLayout = VK_IMAGE_LAYOUT_PRESENT_SRC_KHR;
    vkCmdPipelineBarrier(cb, VK_PIPELINE_STAGE_TRANSFER_BIT, VK_PIPELINE_STAGE_BOTTOM_OF_PIPE_BIT, 0, 0, nullptr, 0,
                         nullptr, 1, &b);
  }
  // Until the submission the command buffer is released on a refusal (as gpu::Context does).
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
  r = vkQueuePresentKHR(ctx_.queue(), &pi);
  IFO_VK_TRY(vkWaitForFences(dev_, 1, fence_.ptr(), VK_TRUE, UINT64_MAX));
  IFO_VK_TRY(vkResetFences(dev_, 1, fence_.ptr()));
  ctx_.free_commands(cb);
  if (grab) {
    // The swapchain's 8-bit values are already display-encoded: taken as they are.
    const size_t n = size_t(grabbed_rect.extent.width) * grabbed_rect.extent.height;
    const auto* px = static_cast<const uint8_t*>(grabbed.mapped());
    const bool bgra = format_ == VK_FORMAT_B8G8R8A8_UNORM;
    *grab = io::PngImage{int(grabbed_rect.extent.width), int(grabbed_rect.extent.height), std::vector<uint8_t>(n * 4)};
    for (size_t i = 0; i < n; ++i) {
      for (size_t c = 0; c < 3; ++c) grab->rgba[4 * i + c] = px[4 * i + (bgra ? 2 - c : c)];
      grab->rgba[4 * i + 3] = 255;
    }
  }
  if (r == VK_ERROR_OUT_OF_DATE_KHR || r == VK_SUBOPTIMAL_KHR) {
    drop_swapchain();
    IFO_TRY_STATUS(make_swapchain());
    return true;
  }
  return false;
}

}  // namespace interfero::ui
