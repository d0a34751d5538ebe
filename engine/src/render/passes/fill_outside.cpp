// The pixels of a cast's region that no ray of the box reaches hold what an empty ray stores (each
// channel's store of its combine's identity: the background for DVR). Computed by one invocation
// into 1x1 images and blitted over the region: a dispatch over the region cost lavapipe 13-30 ms a
// frame (thousands of workgroups doing next to nothing). A format that cannot be blitted is filled
// by that dispatch over the region instead. The cast's own dispatch then overwrites the box's pixels.
#include "ray_cast_pass.hpp"

#include <interfero/gpu/commands.hpp>

#include <algorithm>

namespace interfero::render {

Status RayCastPass::fill_outside(const std::vector<gpu::BindingValue>& b) {
  RayParamsGpu fill = p;
  fill.brick_sweep[2] = 1.0f;
  fill.circle[3] = 0.0f;
  const bool blit = std::all_of(outputs.begin(), outputs.end(), [&](const auto& o) { return I.can_blit(o.format); });
  if (!blit) {
    std::vector<gpu::BindingValue> v = b;
    for (int i = 0; i < 4; ++i) fill.region[i] = region_px[i];
    return dispatch(v, fill, region_px, I.volume->image().view());
  }
  std::vector<gpu::BindingValue> vm = b;
  std::vector<gpu::Image*> miss;
  for (size_t i = 0; i < outputs.size(); ++i) {
    IFO_TRY(made, I.miss_image(outputs[i].format, i));
    gpu::Image& m = *made;
    I.ready(m);
    miss.push_back(&m);
    for (auto& binding : vm)
      if (binding.binding == kFirstOutputBinding + i) binding.view = m.view();
  }
  for (int i = 0; i < 4; ++i) fill.region[i] = i < 2 ? 0 : 1;
  IFO_TRY_STATUS(dispatch(vm, fill, {0, 0, 1, 1}, I.volume->image().view()));
  for (size_t i = 0; i < outputs.size(); ++i)
    gpu::blit_fill(I.cb, *miss[i], I.image(outputs[i].name, outputs[i].format, W, H), region_px);
  // (the blits' layout transitions ordered the miss images' dispatch before them, and the blits
  // before what follows on the outputs)
  pending = false;
  return Ok{};
}

}  // namespace interfero::render
