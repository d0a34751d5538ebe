#include "host_memory.hpp"

#include <interfero/gpu/context.hpp>

#include <spdlog/spdlog.h>

#include <sys/mman.h>

namespace interfero::gpu::detail {

void HostMapping::release() {
  if (ptr) munmap(ptr, bytes);
  ptr = nullptr;
  bytes = 0;
}

bool import_wanted(const Context& ctx, VkDeviceSize bytes) {
  return ctx.imports_host_memory() && bytes >= kImportThreshold;
}

bool allocate_imported(Context& ctx, const VkMemoryRequirements& req, VkMemoryPropertyFlags props,
                       VkDeviceMemory& memory, HostMapping& mapping) {
  constexpr size_t kHuge = size_t(2) << 20;
  const size_t bytes = (size_t(req.size) + kHuge - 1) / kHuge * kHuge;
  // 2 MiB alignment: map one huge page more and trim the ends.
  void* raw = mmap(nullptr, bytes + kHuge, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
  if (raw == MAP_FAILED) return false;
  const uintptr_t start = reinterpret_cast<uintptr_t>(raw), aligned = (start + kHuge - 1) / kHuge * kHuge;
  if (aligned > start) munmap(raw, aligned - start);
  if (const size_t tail = start + bytes + kHuge - (aligned + bytes); tail > 0)
    munmap(reinterpret_cast<void*>(aligned + bytes), tail);
  HostMapping m{reinterpret_cast<void*>(aligned), bytes};
  madvise(m.ptr, bytes, MADV_HUGEPAGE);
  VkMemoryHostPointerPropertiesEXT hp{VK_STRUCTURE_TYPE_MEMORY_HOST_POINTER_PROPERTIES_EXT};
  if (ctx.host_pointer_properties()(ctx.device(), kHostHandle, m.ptr, &hp) != VK_SUCCESS) {
    m.release();
    return false;
  }
  const std::optional<uint32_t> found = ctx.find_memory_type(req.memoryTypeBits & hp.memoryTypeBits, props);
  if (!found) {  // (no importable type: the caller allocates ordinary memory)
    m.release();
    return false;
  }
  const uint32_t type = *found;
  VkImportMemoryHostPointerInfoEXT imp{VK_STRUCTURE_TYPE_IMPORT_MEMORY_HOST_POINTER_INFO_EXT};
  imp.handleType = kHostHandle;
  imp.pHostPointer = m.ptr;
  VkMemoryAllocateInfo ai{VK_STRUCTURE_TYPE_MEMORY_ALLOCATE_INFO};
  ai.pNext = &imp;
  ai.allocationSize = bytes;
  ai.memoryTypeIndex = type;
  if (vkAllocateMemory(ctx.device(), &ai, nullptr, &memory) != VK_SUCCESS) {
    spdlog::debug("host memory import of {} MiB failed; allocating as usual", bytes >> 20);
    m.release();
    return false;
  }
  mapping = m;
  return true;
}

}  // namespace interfero::gpu::detail
