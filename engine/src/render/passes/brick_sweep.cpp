// A bricked volume's cast: one dispatch a brick a sweep (ray_loop.glsl, BRICK_AXIS), each over the
// pixels its brick (and the twin's) projects to (render/cast_plan.hpp: brick_sweep); the sweep's
// last dispatch covers the cast's whole region, for the background. A streamed brick is made
// resident first; a split render's process casts its own slab's bricks and its partial states are
// reduced over the processes (split_reduce.hpp) before one dispatch stores them.
#include "ray_cast_pass.hpp"

namespace interfero::render {

Status RayCastPass::sweep_bricks(std::vector<gpu::BindingValue>& v) {
  const bool split = I.volume->plan().split;
  auto cast_bricks = [&]() -> Status {
    for (const auto& bd : brick_passes) {
      if (split && !I.volume->owned(bd.brick)) continue;  // another process's slab
      if (!I.volume->resident(bd.brick)) {
        // Streaming: what was recorded may still read the slot about to be refilled.
        IFO_TRY_STATUS(I.flush());
        IFO_TRY_STATUS(I.volume->make_resident(I.ctx, bd.brick));
      }
      RayParamsGpu q = p;
      q.brick[0] = bd.owned_lo;
      q.brick[1] = bd.owned_hi;
      q.brick[2] = bd.tex_lo;
      q.brick[3] = bd.tex_inv_len;
      q.brick_sweep[0] = float(bd.sweep);
      // (a split render's states stay states until they are reduced)
      q.brick_sweep[1] = bd.last && !split ? 1.0f : 0.0f;
      for (int i = 0; i < 4; ++i) q.region[i] = bd.rect[i];
      IFO_TRY_STATUS(dispatch(v, q, bd.rect, I.volume->image(bd.brick).view()));
    }
    return Ok{};
  };
  if (!split) return cast_bricks();
  std::vector<std::pair<std::string, VkFormat>> named;
  for (const auto& o : outputs) named.emplace_back(o.name, o.format);
  const Renderer::Impl::Dispatch store = [&](const RayParamsGpu& params, const std::array<int, 4>& r, VkImageView view) {
    return dispatch(v, params, r, view);
  };
  return I.reduce_split(cast_bricks(), p, named, partials, dirs, rect, region_px, W, H, store);
}

}  // namespace interfero::render
