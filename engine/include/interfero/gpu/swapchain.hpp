#pragma once
// The images a window shows, on the context's surface (ContextOptions::make_surface): made at the
// window's size, one frame in flight, FIFO. It owns the swapchain, its images' views and layouts, the
// acquire and present semaphores and the frame's fence, and records what a frame does to an image
// (clear, blit, read back, the layout a render pass wants), so that a presenter calls no Vulkan
// command of its own.
#include <vulkan/vulkan.h>

#include <array>
#include <memory>
#include <optional>
#include <vector>

#include <interfero/core/error.hpp>
#include <interfero/gpu/device_handle.hpp>
#include <interfero/gpu/resources.hpp>

namespace interfero::gpu {

class Context;

class Swapchain {
 public:
  // The surface's format: B8G8R8A8 or R8G8B8A8 where it offers one; no images yet (make()).
  static Result<std::unique_ptr<Swapchain>> create(Context& ctx);
  ~Swapchain();
  Swapchain(const Swapchain&) = delete;
  Swapchain& operator=(const Swapchain&) = delete;

  VkFormat format() const { return format_; }
  VkExtent2D extent() const { return extent_; }
  bool exists() const { return bool(swapchain_); }  // false before make() and while minimised
  // Whether the window system lets its images be read back (read_back()).
  bool can_read_back() const { return can_read_back_; }
  size_t image_count() const { return images_.size(); }
  VkImageView view(uint32_t index) const { return views_[index].get(); }

  // The images at the surface's size (or `window`'s, where the surface leaves it to the window);
  // none while minimised (a zero size). drop() first waits for the device.
  Status make(VkExtent2D window);
  void drop();

  // The next image to draw, or none when the swapchain is out of date (make it again).
  Result<std::optional<uint32_t>> acquire();
  // Commands on image `index` in `cb`, each ordered after what came before on it:
  void clear(VkCommandBuffer cb, uint32_t index, const std::array<float, 4>& rgba);  // the whole image
  // `src` (TRANSFER_SRC) scaled into `area`, linear.
  void blit(VkCommandBuffer cb, uint32_t index, Image& src, VkRect2D area);
  // `rect`'s texels into `out` (tightly packed, the image's format).
  void read_back(VkCommandBuffer cb, uint32_t index, VkRect2D rect, const Buffer& out);
  // Into `layout`; a render pass whose final layout is `layout` tells it with rendered().
  void transition(VkCommandBuffer cb, uint32_t index, VkImageLayout layout);
  void rendered(uint32_t index, VkImageLayout final_layout) { layouts_[index] = final_layout; }
  // Submits `cb` (it waits for the acquired image), presents image `index` (moved to PRESENT_SRC
  // first where it is not) and waits for the frame; `cb` is released. True when the swapchain is
  // out of date or suboptimal afterwards (make it again).
  Result<bool> submit_and_present(VkCommandBuffer cb, uint32_t index);

 private:
  explicit Swapchain(Context& ctx) : ctx_(ctx) {}
  Context& ctx_;
  VkDevice dev_ = VK_NULL_HANDLE;
  VkFormat format_ = VK_FORMAT_B8G8R8A8_UNORM;
  VkExtent2D extent_{};
  bool can_read_back_ = false;
  DeviceHandle<VkSemaphore, vkDestroySemaphore> acquired_, drawn_;
  DeviceHandle<VkFence, vkDestroyFence> fence_;
  // (declared before its views, so that they go first; its images are its own)
  DeviceHandle<VkSwapchainKHR, vkDestroySwapchainKHR> swapchain_;
  std::vector<VkImage> images_;
  std::vector<VkImageLayout> layouts_;
  std::vector<DeviceHandle<VkImageView, vkDestroyImageView>> views_;
};

}  // namespace interfero::gpu
