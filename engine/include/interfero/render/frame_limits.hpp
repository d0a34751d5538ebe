#pragma once
// Whether the device can hold a frame of a given size, decided before anything is allocated, so
// that a frame too large for it is refused as bad input with the limit it passes (a 16384x16384
// frame on lavapipe used to fail inside vkAllocateMemory, exit 2). Pure: tested on the CPU with
// made-up limits; the renderer fills them from gpu::Context (limits() and memory_budget()).
#include <cstdint>
#include <string>

#include <interfero/core/error.hpp>

namespace interfero::render {

struct FrameDeviceLimits {
  std::string device;                   // its name, for the message
  uint32_t max_image_dimension_2d = 0;  // pixels a side (maxImageDimension2D)
  uint64_t max_image_bytes = 0;         // bytes of one RGBA float image (maxResourceSize); 0: unknown
  uint64_t max_allocation = 0;          // bytes of one allocation (maxMemoryAllocationSize); 0: unknown
  uint64_t available = 0;               // bytes of device memory this frame may still take
  std::string available_source;         // what bounds `available` (gpu::MemoryBudget::source)
};

// Bytes of a frame's largest image, an RGBA float32 one (16 bytes a pixel), which is also what its
// read-back buffer takes.
uint64_t frame_image_bytes(int width, int height);

// A w x h frame needs at least one such image, which takes `image_memory` bytes of device memory
// (its memory requirements: at least frame_image_bytes, more where the driver pads; 0: the device
// would not create it), and its read-back buffer: refused (an input error naming the size, the
// limit and the device) when a side passes the device's largest 2-D image, the image passes its
// largest allocation or its largest image (lavapipe pads: 11585x11585, 2047.8 MiB of pixels, needs
// just over its 2048 MiB allocation), or the two pass the memory available. A frame that
// passes may still need more (a mode's own passes, more channels): those are refused where they
// are allocated.
Status check_frame_fits(int width, int height, uint64_t image_memory, const FrameDeviceLimits& device);

}  // namespace interfero::render
