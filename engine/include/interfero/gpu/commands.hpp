#pragma once
// The transfer and barrier commands the renderer records between its dispatches: the one place
// besides the RAII owners where render/ reaches Vulkan's vkCmd* (render/ records through these).
// Every graph image sits in GENERAL between passes (render/renderer_impl.hpp: Impl::ready).
#include <array>
#include <span>
#include <utility>

#include <interfero/gpu/context.hpp>
#include <interfero/gpu/resources.hpp>

namespace interfero::gpu {

// Clears `image` (in GENERAL) to `value`, then orders the clear before later compute reads and
// writes (bricks add to what the clear left).
void clear_for_compute(VkCommandBuffer cb, Image& image, const std::array<float, 4>& value);
// The same for several images, with one barrier after all the clears.
void clear_for_compute(VkCommandBuffer cb, std::span<const std::pair<Image*, std::array<float, 4>>> images);
// Orders every compute write before later compute reads and writes and transfer reads.
void compute_barrier(VkCommandBuffer cb);
// `src` (1x1) stretched over `rect` = {x0, y0, x1, y1} of `dst`, nearest; both back in GENERAL after.
void blit_fill(VkCommandBuffer cb, Image& src, Image& dst, const std::array<int, 4>& rect);
// Whether images of `format` can be blitted (optimal tiling, source and destination).
bool can_blit(Context& ctx, VkFormat format);
// `image`'s texels into `buffer` (tightly packed); the image is left in TRANSFER_SRC.
void copy_to_buffer(VkCommandBuffer cb, Image& image, const Buffer& buffer);
// `src`'s texels as they are into `dst` of the same size (TRANSFER_SRC and TRANSFER_DST).
void copy_image(VkCommandBuffer cb, const Image& src, const Image& dst);
// A render pass over `framebuffer` (the whole `extent`), inline contents; and its end.
void begin_render_pass(VkCommandBuffer cb, VkRenderPass pass, VkFramebuffer framebuffer, VkExtent2D extent);
void end_render_pass(VkCommandBuffer cb);
// Orders the transfers before the host reads their buffers.
void host_read_barrier(VkCommandBuffer cb);
// Pipeline barriers recorded on this thread so far (every one above and Image::transition's): what
// a frame's recording costs in them, for the benchmark and the tests.
struct RecordedCounts {
  uint64_t barriers = 0;          // every pipeline barrier
  uint64_t compute_barriers = 0;  // of them compute_barrier's (compute writes before what follows)
  uint64_t dispatches = 0;
};
RecordedCounts recorded_counts();
void count_barrier();
void count_dispatch();

}  // namespace interfero::gpu
