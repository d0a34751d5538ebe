#pragma once
// Device memory in the engine's own huge-page mappings, imported with VK_EXT_external_memory_host,
// for large allocations on a CPU device (lavapipe). There device memory is host memory allocated
// 4 KiB pages at a time, and the first touch of each page costs ~16 us on these machines
// (core/byte_buffer.hpp): uploading a 537 MB volume was mostly page faults. A resource that may
// be bound to such memory must say so when it is created (kHostHandle in its external-memory info).
#include <vulkan/vulkan.h>

#include <cstddef>

namespace interfero::gpu {
class Context;
}

namespace interfero::gpu::detail {

constexpr VkExternalMemoryHandleTypeFlagBits kHostHandle = VK_EXTERNAL_MEMORY_HANDLE_TYPE_HOST_ALLOCATION_BIT_EXT;
constexpr VkDeviceSize kImportThreshold = VkDeviceSize(4) << 20;  // below this, faults are few anyway

// The mapping behind an imported allocation (freed after the VkDeviceMemory).
struct HostMapping {
  void* ptr = nullptr;
  size_t bytes = 0;
  void release();
};

// Whether an allocation of about `bytes` should be imported.
bool import_wanted(const Context& ctx, VkDeviceSize bytes);
// Maps req.size rounded up to 2 MiB (huge pages advised) and imports it with a memory type allowed
// by req and the pointer that has `props`. False, with nothing allocated, when no type fits or the
// import fails: the caller then allocates as usual.
bool allocate_imported(Context& ctx, const VkMemoryRequirements& req, VkMemoryPropertyFlags props,
                       VkDeviceMemory& memory, HostMapping& mapping);

}  // namespace interfero::gpu::detail
