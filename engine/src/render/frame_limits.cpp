#include <interfero/render/frame_limits.hpp>

#include <algorithm>

#include <fmt/format.h>

namespace interfero::render {

namespace {
uint64_t mib(uint64_t bytes) { return (bytes + (uint64_t(1) << 20) - 1) >> 20; }
}  // namespace

uint64_t frame_image_bytes(int width, int height) { return uint64_t(width) * uint64_t(height) * 16; }

Status check_frame_fits(int width, int height, uint64_t image_memory, const FrameDeviceLimits& d) {
  if (width <= 0 || height <= 0)
    return input_error(fmt::format("image size {}x{}: a side of at least 1 pixel", width, height));
  const uint64_t side = uint64_t(std::max(width, height));
  if (side > d.max_image_dimension_2d)
    return input_error(fmt::format("image size {}x{}: {} pixels a side is more than {}'s largest 2-D image, {} "
                                   "(maxImageDimension2D)",
                                   width, height, side, d.device, d.max_image_dimension_2d));
  if (image_memory == 0)
    return input_error(fmt::format("image size {}x{}: {} cannot make an RGBA float image of that size", width, height,
                                   d.device));
  const uint64_t image = std::max(image_memory, frame_image_bytes(width, height));
  if (d.max_allocation > 0 && image > d.max_allocation)
    return input_error(fmt::format("image size {}x{}: one RGBA float image of it takes {} MiB, more than {} allocates "
                                   "at once, {} MiB (maxMemoryAllocationSize)",
                                   width, height, mib(image), d.device, d.max_allocation >> 20));
  if (d.max_image_bytes > 0 && image > d.max_image_bytes)
    return input_error(fmt::format("image size {}x{}: one RGBA float image of it takes {} MiB, more than {}'s largest "
                                   "image of that format, {} MiB (maxResourceSize)",
                                   width, height, mib(image), d.device, d.max_image_bytes >> 20));
  // (the read-back buffer holds the pixels unpadded)
  const uint64_t need = image + frame_image_bytes(width, height);
  if (need > d.available)
    return input_error(fmt::format("image size {}x{}: a frame needs at least {} MiB of device memory (an RGBA float "
                                   "image and its read-back), {} MiB is available on {} ({})",
                                   width, height, mib(need), d.available >> 20, d.device, d.available_source));
  return Ok{};
}

}  // namespace interfero::render
