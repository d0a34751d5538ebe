#pragma once
// One Vulkan instance + device + compute queue. Owns the debug messenger that turns every
// validation message into a counted error (a validation message is a bug).

#include <vulkan/vulkan.h>

#include <atomic>
#include <cstdint>
#include <optional>

#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include <interfero/core/error.hpp>

namespace interfero::gpu {

struct ContextOptions {
  bool validation = false;      // Khronos validation layer + messenger
  std::string device_name;      // substring of the device name; empty = best available
  // A window to present to (the viewer): the instance extensions its surface needs, and the
  // surface's maker, called once the instance exists. The device then needs a queue that computes,
  // draws and presents, and VK_KHR_swapchain.
  std::vector<std::string> instance_extensions;
  std::function<VkSurfaceKHR(VkInstance)> make_surface;
  // Bytes of device memory this context's buffers and images may hold together; 0: no limit but
  // the device's. A Buffer or Image past it is refused as the driver's own refusal is (an error
  // value, never an exception): to share a device, and to test that every allocation site reports.
  uint64_t memory_limit = 0;
};

// (new fields go last: tests and tools initialise the first three in order)
struct DeviceLimits {
  uint32_t max_image_dimension_3d = 0;
  uint64_t max_memory_allocation = 0;   // bytes of one allocation (maxMemoryAllocationSize)
  uint64_t largest_heap = 0;            // bytes
  uint32_t max_image_dimension_2d = 0;  // texels a side of a 2-D image (a frame's images)
  uint64_t min_uniform_offset_alignment = 256;  // bytes (minUniformBufferOffsetAlignment)
};

// Device-local memory this process may still allocate, bytes: on a CPU device (lavapipe), whose
// device memory is host memory, the host's available memory (its heap's size is a nominal 2 GiB
// that it does not hold anyone to: an 8192x8192 frame's 2 GiB of images render); else the
// driver's budget less its usage (VK_EXT_memory_budget), or without that extension the largest
// device-local heap less what this context holds. ContextOptions::memory_limit is not in it: an
// allocation past that limit is refused where it is made, as the driver's own refusal would be
// (what the limit is for: tests/test_renderer.cpp walks it through every allocation of a frame).
struct MemoryBudget {
  uint64_t available = 0;
  const char* source = "";  // what bounds it, for a message ("the host's available memory", ...)
};

// What one image of a format and usage may be (vkGetPhysicalDeviceImageFormatProperties).
struct ImageFormatLimits {
  bool supported = false;
  uint32_t max_width = 0, max_height = 0;  // texels
  uint64_t max_bytes = 0;                  // maxResourceSize, bytes (lavapipe: 4 GiB less 1 byte for RGBA float)
};

class Context {
 public:
  static Result<std::unique_ptr<Context>> create(const ContextOptions& options);
  ~Context();
  Context(const Context&) = delete;
  Context& operator=(const Context&) = delete;

  VkInstance instance() const { return instance_; }
  VkSurfaceKHR surface() const { return surface_; }
  VkPhysicalDevice physical_device() const { return physical_; }
  VkDevice device() const { return device_; }
  VkQueue queue() const { return queue_; }
  uint32_t queue_family() const { return queue_family_; }
  const std::string& device_name() const { return device_name_; }
  const DeviceLimits& limits() const { return limits_; }
  // A CPU device (lavapipe): its device memory is host memory.
  bool cpu_device() const { return cpu_device_; }
  bool validation_enabled() const { return validation_; }
  float timestamp_period_ns() const { return timestamp_period_ns_; }
  // shaderFloat64 is supported and enabled (the ray loop's per-ray setup then runs in double).
  bool has_float64() const { return float64_; }
  // Large allocations are made in the engine's own huge-page mappings and imported
  // (VK_EXT_external_memory_host): on a CPU device only, where device memory is host memory anyway.
  // INTERFERO_NO_HOST_IMPORT=1 turns it off (to compare).
  bool imports_host_memory() const { return host_import_ != nullptr; }
  PFN_vkGetMemoryHostPointerPropertiesEXT host_pointer_properties() const { return host_import_; }
  VkDeviceSize host_import_alignment() const { return host_import_alignment_; }

  // Records commands into a one-time command buffer, submits and waits on a fence.
  Status submit_and_wait(const std::function<void(VkCommandBuffer)>& record);
  // The same in two halves, for work recorded across calls: a begun primary command buffer, and
  // its end, submission, wait and release (released on an error too, unless the wait failed:
  // a lost device).
  Result<VkCommandBuffer> begin_commands();
  Status submit_and_wait(VkCommandBuffer cb);
  // Releases a command buffer from begin_commands that the caller submitted itself.
  void free_commands(VkCommandBuffer cb);

  // Device memory held by this context's live buffers and images, and the limit (options; it
  // may be changed at any time: it applies to allocations from then on).
  uint64_t memory_in_use() const { return memory_in_use_.load(std::memory_order_relaxed); }
  uint64_t memory_limit() const { return memory_limit_; }
  void set_memory_limit(uint64_t bytes) { memory_limit_ = bytes; }
  // Queried anew each call (the budget moves as this and other processes allocate).
  MemoryBudget memory_budget() const;
  // 2-D, optimal tiling.
  ImageFormatLimits image_format_limits(VkFormat format, VkImageUsageFlags usage) const;
  // The device memory one such image of width x height texels needs (its memory requirements: a
  // driver may pad rows or tiles, as lavapipe does), found without allocating any; 0 when the
  // device would not even create it.
  uint64_t image_memory_bytes(VkFormat format, VkImageUsageFlags usage, uint32_t width, uint32_t height) const;
  std::atomic<uint64_t>& memory_counter() { return memory_in_use_; }

  // The first memory type among `type_bits` with `props`, or none (the caller decides what that means).
  std::optional<uint32_t> find_memory_type(uint32_t type_bits, VkMemoryPropertyFlags props) const;

  // Validation messages of severity warning or error seen so far.
  size_t validation_message_count() const;
  std::vector<std::string> validation_messages() const;
  void clear_validation_messages();

  // Lists the physical devices (name and type) for `--device` help and errors.
  static std::vector<std::string> list_devices();

 private:
  Context() = default;
  static VKAPI_ATTR VkBool32 VKAPI_CALL debug_callback(VkDebugUtilsMessageSeverityFlagBitsEXT severity,
                                                       VkDebugUtilsMessageTypeFlagsEXT types,
                                                       const VkDebugUtilsMessengerCallbackDataEXT* data,
                                                       void* user);

  VkInstance instance_ = VK_NULL_HANDLE;
  VkSurfaceKHR surface_ = VK_NULL_HANDLE;
  VkDebugUtilsMessengerEXT messenger_ = VK_NULL_HANDLE;
  VkPhysicalDevice physical_ = VK_NULL_HANDLE;
  VkDevice device_ = VK_NULL_HANDLE;
  VkQueue queue_ = VK_NULL_HANDLE;
  uint32_t queue_family_ = 0;
  VkCommandPool command_pool_ = VK_NULL_HANDLE;
  VkFence fence_ = VK_NULL_HANDLE;
  std::string device_name_;
  DeviceLimits limits_;
  VkPhysicalDeviceMemoryProperties memory_props_{};
  bool validation_ = false;
  bool float64_ = false;
  bool memory_budget_ext_ = false;  // VK_EXT_memory_budget enabled
  bool cpu_device_ = false;         // device memory is host memory
  PFN_vkGetMemoryHostPointerPropertiesEXT host_import_ = nullptr;
  VkDeviceSize host_import_alignment_ = 0;
  float timestamp_period_ns_ = 1.0f;
  uint64_t memory_limit_ = 0;
  std::atomic<uint64_t> memory_in_use_{0};
  mutable std::mutex messages_mutex_;
  std::vector<std::string> messages_;
};

}  // namespace interfero::gpu
