#pragma once
#include <vulkan/vulkan.h>

#include <interfero/core/error.hpp>

namespace interfero::gpu {

const char* vk_result_name(VkResult r);

}  // namespace interfero::gpu

// A failed Vulkan call, as a value in a function that returns Result or Status: a driver's refusal
// (device memory, a lost device, an unsupported request) is an environment failure (exit code 2)
// for the caller to report, never an exception.
#define IFO_VK_TRY(call)                                                                  \
  do {                                                                                    \
    VkResult ifo_vk_r_ = (call);                                                          \
    if (ifo_vk_r_ != VK_SUCCESS)                                                          \
      return ::interfero::internal_error(::fmt::format("Vulkan call {} failed: {} ({}:{})", #call, \
                                                       ::interfero::gpu::vk_result_name(ifo_vk_r_), __FILE__, __LINE__)); \
  } while (0)
