#pragma once
// The window's side of the viewer: its gpu::Swapchain (one frame in flight: the frame waits for its
// fence, the renderer's next frame rewrites the image shown), Dear ImGui's Vulkan and GLFW backends
// with their render pass and framebuffers, and the blit of the device's composite to the window.
// Every Vulkan object it makes has an owner (gpu::DeviceHandle); it records no Vulkan command of its
// own (gpu::Swapchain and gpu/commands do).
#include <memory>
#include <optional>
#include <vector>

#include <interfero/core/error.hpp>
#include <interfero/gpu/context.hpp>
#include <interfero/gpu/device_handle.hpp>
#include <interfero/gpu/resources.hpp>
#include <interfero/gpu/swapchain.hpp>
#include <interfero/io/image_io.hpp>

struct GLFWwindow;

namespace interfero::ui {

class Presenter {
 public:
  static Result<std::unique_ptr<Presenter>> create(GLFWwindow* window, gpu::Context& ctx);
  ~Presenter();
  Presenter(const Presenter&) = delete;
  Presenter& operator=(const Presenter&) = delete;

  VkExtent2D extent() const { return swapchain_->extent(); }
  // Whether the window system lets the swapchain be read back (`grab`).
  bool can_grab() const { return swapchain_->can_read_back(); }
  // Follows the window's size: a new swapchain when it changed (or went). True when it changed.
  Result<bool> follow_window();
  // Whether the window's images are B8G8R8A8: frames given to present() then hold B, G, R, A in
  // their R8G8B8A8 texels (render::FrameOutputs::display_bgra), copied as they are.
  bool wants_bgra() const { return swapchain_->format() == VK_FORMAT_B8G8R8A8_UNORM; }
  // Begins Dear ImGui's frame (the backends' and the context's).
  void begin_ui();
  // What a grab reads back: the window as shown (panels, markers, notices), or the image area
  // alone, before Dear ImGui draws over it (a recording's frames).
  enum class Grab { Window, Image };
  // The window cleared dark grey, `frame` (null: none, as while the volume loads) blitted, scaled,
  // into `area` (window pixels: the part of the window beside the panel), and ImGui's draw data
  // over both. With `grab`, also what `what` names, RGBA8 display-encoded.
  // True when the swapchain was out of date and was made again (the next frame should render).
  Result<bool> present(gpu::Image* frame, VkRect2D area, io::PngImage* grab = nullptr, Grab what = Grab::Window);

 private:
  Presenter(GLFWwindow* window, gpu::Context& ctx) : window_(window), ctx_(ctx) {}
  Status init();
  Status make_swapchain();
  void drop_swapchain();

  GLFWwindow* window_;
  gpu::Context& ctx_;
  VkDevice dev_ = VK_NULL_HANDLE;
  bool imgui_ready_ = false;
  gpu::Image bgra_;  // a B8G8R8A8 frame's texels, copied from the renderer's (then blitted as the same format)
  gpu::DeviceHandle<VkRenderPass, vkDestroyRenderPass> render_pass_;
  gpu::DeviceHandle<VkDescriptorPool, vkDestroyDescriptorPool> imgui_pool_;
  // (declared before the framebuffers over its views, so that they go first)
  std::unique_ptr<gpu::Swapchain> swapchain_;
  std::vector<gpu::DeviceHandle<VkFramebuffer, vkDestroyFramebuffer>> framebuffers_;
};

}  // namespace interfero::ui
