#pragma once
// The window's side of the viewer: the swapchain on the window's surface, one frame in flight (the
// frame waits for its fence: the renderer's next frame rewrites the image shown), Dear ImGui's
// Vulkan and GLFW backends, and the blit of the device's composite to the window. Every Vulkan
// object it makes has an owner (gpu::DeviceHandle); nothing is destroyed by hand.
#include <memory>
#include <optional>
#include <vector>

#include <interfero/core/error.hpp>
#include <interfero/gpu/context.hpp>
#include <interfero/gpu/device_handle.hpp>
#include <interfero/gpu/resources.hpp>
#include <interfero/io/image_io.hpp>

struct GLFWwindow;

namespace interfero::ui {

class Presenter {
 public:
  static Result<std::unique_ptr<Presenter>> create(GLFWwindow* window, gpu::Context& ctx);
  ~Presenter();
  Presenter(const Presenter&) = delete;
  Presenter& operator=(const Presenter&) = delete;

  VkExtent2D extent() const { return extent_; }
  // Whether the window system lets the swapchain be read back (`grab`).
  bool can_grab() const { return can_grab_; }
  // Follows the window's size: a new swapchain when it changed (or went). True when it changed.
  Result<bool> follow_window();
  // Whether the window's images are B8G8R8A8: frames given to present() then hold B, G, R, A in
  // their R8G8B8A8 texels (render::FrameOutputs::display_bgra), copied as they are.
  bool wants_bgra() const { return format_ == VK_FORMAT_B8G8R8A8_UNORM; }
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
  VkFormat format_ = VK_FORMAT_B8G8R8A8_UNORM;
  VkExtent2D extent_{};
  bool can_grab_ = false;
  bool imgui_ready_ = false;
  gpu::Image bgra_;  // a B8G8R8A8 frame's texels, copied from the renderer's (then blitted as the same format)
  gpu::DeviceHandle<VkRenderPass, vkDestroyRenderPass> render_pass_;
  gpu::DeviceHandle<VkDescriptorPool, vkDestroyDescriptorPool> imgui_pool_;
  gpu::DeviceHandle<VkSemaphore, vkDestroySemaphore> acquired_, drawn_;
  gpu::DeviceHandle<VkFence, vkDestroyFence> fence_;
  // (declared before its views and framebuffers, so that they go first; its images are its own)
  gpu::DeviceHandle<VkSwapchainKHR, vkDestroySwapchainKHR> swapchain_;
  std::vector<VkImage> images_;
  std::vector<gpu::DeviceHandle<VkImageView, vkDestroyImageView>> views_;
  std::vector<gpu::DeviceHandle<VkFramebuffer, vkDestroyFramebuffer>> framebuffers_;
};

}  // namespace interfero::ui
