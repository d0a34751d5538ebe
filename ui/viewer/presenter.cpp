#include "presenter.hpp"

#define GLFW_INCLUDE_VULKAN
#include <GLFW/glfw3.h>
#include <backends/imgui_impl_glfw.h>
#include <backends/imgui_impl_vulkan.h>
#include <imgui.h>

#include <interfero/gpu/commands.hpp>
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
  IFO_TRY(swapchain, gpu::Swapchain::create(ctx_));
  swapchain_ = std::move(swapchain);
  // Render pass for ImGui over the blitted frame (Dear ImGui 1.86's Vulkan backend needs one).
  VkAttachmentDescription att{};
  att.format = swapchain_->format();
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
  ii.ImageCount = uint32_t(std::max<size_t>(2, swapchain_->image_count()));
  ii.MSAASamples = VK_SAMPLE_COUNT_1_BIT;
  ImGui_ImplVulkan_Init(&ii, render_pass_.get());
  imgui_ready_ = true;
  IFO_TRY_STATUS(ctx_.submit_and_wait([](VkCommandBuffer cb) { ImGui_ImplVulkan_CreateFontsTexture(cb); }));
  ImGui_ImplVulkan_DestroyFontUploadObjects();
  return Ok{};
}

Status Presenter::make_swapchain() {
  int fw = 0, fh = 0;
  glfwGetFramebufferSize(window_, &fw, &fh);
  IFO_TRY_STATUS(swapchain_->make({uint32_t(fw), uint32_t(fh)}));
  if (!swapchain_->exists()) return Ok{};  // minimised
  const VkExtent2D e = swapchain_->extent();
  for (uint32_t i = 0; i < swapchain_->image_count(); ++i) {
    const VkImageView v = swapchain_->view(i);
    VkFramebufferCreateInfo fb{VK_STRUCTURE_TYPE_FRAMEBUFFER_CREATE_INFO};
    fb.renderPass = render_pass_.get();
    fb.attachmentCount = 1;
    fb.pAttachments = &v;
    fb.width = e.width;
    fb.height = e.height;
    fb.layers = 1;
    VkFramebuffer f = VK_NULL_HANDLE;
    IFO_VK_TRY(vkCreateFramebuffer(dev_, &fb, nullptr, &f));
    framebuffers_.emplace_back(dev_, f);
  }
  return Ok{};
}

void Presenter::drop_swapchain() {
  if (!dev_) return;
  vkDeviceWaitIdle(dev_);  // (before the framebuffers go: no frame may still use them)
  framebuffers_.clear();
  swapchain_->drop();
}

Result<bool> Presenter::follow_window() {
  int fw = 0, fh = 0;
  glfwGetFramebufferSize(window_, &fw, &fh);
  const VkExtent2D e = swapchain_->extent();
  if (swapchain_->exists() && uint32_t(fw) == e.width && uint32_t(fh) == e.height) return false;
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
  if (!swapchain_->exists()) return false;
  IFO_TRY(acquired, swapchain_->acquire());
  if (!acquired) {
    drop_swapchain();
    IFO_TRY_STATUS(make_swapchain());
    return true;
  }
  const uint32_t index = *acquired;
  const VkExtent2D extent = swapchain_->extent();
  // What the frame needs is made before its commands are begun, so that a refusal leaves none behind.
  if (grab && !can_grab()) return input_error("this window system's swapchain cannot be read back (grab)");
  // (the area within the window: a frame's area follows the window's size a frame late)
  area.offset.x = std::clamp(area.offset.x, 0, int32_t(extent.width));
  area.offset.y = std::clamp(area.offset.y, 0, int32_t(extent.height));
  area.extent.width = std::min(area.extent.width, extent.width - uint32_t(area.offset.x));
  area.extent.height = std::min(area.extent.height, extent.height - uint32_t(area.offset.y));
  const bool blit = frame && area.extent.width > 0 && area.extent.height > 0;
  if (!blit) what = Grab::Window;
  const VkRect2D grabbed_rect = what == Grab::Image ? area : VkRect2D{{0, 0}, extent};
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
    bgra_.transition(cb, VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL);
    gpu::copy_image(cb, *frame, bgra_);
    bgra_.transition(cb, VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL);
    frame = &bgra_;
  }
  // The whole window dark grey (under the panel, and around an image that has not yet followed a
  // resize), then the frame into its area.
  swapchain_->clear(cb, index, {0.08f, 0.08f, 0.1f, 1.0f});
  if (blit) swapchain_->blit(cb, index, *frame, area);
  // (the image area as blitted, before the panel and markers are drawn over it)
  if (grab && what == Grab::Image) swapchain_->read_back(cb, index, grabbed_rect, grabbed);
  swapchain_->transition(cb, index, VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL);
  gpu::begin_render_pass(cb, render_pass_.get(), framebuffers_[index].get(), extent);
  ImGui_ImplVulkan_RenderDrawData(ImGui::GetDrawData(), cb);
  gpu::end_render_pass(cb);
  swapchain_->rendered(index, VK_IMAGE_LAYOUT_PRESENT_SRC_KHR);  // (the render pass's final layout)
  if (grab && what == Grab::Window) swapchain_->read_back(cb, index, grabbed_rect, grabbed);
  IFO_TRY(out_of_date, swapchain_->submit_and_present(cb, index));
  if (grab) {
    // The swapchain's 8-bit values are already display-encoded: taken as they are.
    const size_t n = size_t(grabbed_rect.extent.width) * grabbed_rect.extent.height;
    const auto* px = static_cast<const uint8_t*>(grabbed.mapped());
    const bool bgra = wants_bgra();
    *grab = io::PngImage{int(grabbed_rect.extent.width), int(grabbed_rect.extent.height), std::vector<uint8_t>(n * 4)};
    for (size_t i = 0; i < n; ++i) {
      for (size_t c = 0; c < 3; ++c) grab->rgba[4 * i + c] = px[4 * i + (bgra ? 2 - c : c)];
      grab->rgba[4 * i + 3] = 255;
    }
  }
  if (out_of_date) {
    drop_swapchain();
    IFO_TRY_STATUS(make_swapchain());
    return true;
  }
  return false;
}

}  // namespace interfero::ui
