// The automatic display ranges as a graph pass (engine/shaders/display_range.comp, asked for with
// FrameOutputs::auto_display_range): one workgroup an image to be composited (the context, then each
// lens), each finding its luminance percentiles over its region; their texels are the compositor's
// ranges (passes/composite.cpp) and come back to the host (Frame::display_ranges).
#include "../renderer_impl.hpp"

#include <interfero/core/paths.hpp>

#include <cstring>

namespace interfero::render {

namespace {

// std430 mirror of RangeParams in display_range.comp.
struct RangeParamsGpu {
  float cfg[4];
  float region[kMaxCompositeLenses + 1][4];
  float look[kMaxCompositeLenses + 1][4];  // kind, unused, the mode's lo, hi
};

}  // namespace

Status Renderer::Impl::add_display_ranges(graph::FrameGraph& graph_, const std::vector<std::string>& shown,
                                          const std::vector<IfoRegion>& regions,
                                          const std::vector<std::array<float, 2>>& own, std::array<float, 2> percentiles) {
  Impl& I = *this;
  RangeParamsGpu p{};
  // (every second pixel each way: a quarter of the reads; the percentiles move by less than the
  // display's 8 bits resolve on the images tried, docs/numerics.md)
  p.cfg[0] = percentiles[0] / 100.0f;
  p.cfg[1] = percentiles[1] / 100.0f;
  p.cfg[2] = 2.0f;
  for (size_t k = 0; k < shown.size(); ++k) {
    const IfoRegion& g = regions[k];
    const float region[4] = {g.x0, g.y0, g.x1, g.y1}, look[4] = {float(g.kind), 0.0f, own[k][0], own[k][1]};
    std::copy(region, region + 4, p.region[k]);
    std::copy(look, look + 4, p.look[k]);
  }
  IFO_TRY(pipeline, pipelines.get(PipelineCache::Kind::DisplayRange, 0, frames, [&]() -> Result<gpu::ComputePipeline> {
    auto spirv = pipelines.compiler().compile_compute_file(shader_dir() / "display_range.comp", {});
    if (!spirv) return spirv.error();
    std::vector<gpu::BindingSlot> slots;
    for (uint32_t b = 0; b <= kMaxCompositeLenses; ++b) slots.push_back({b, gpu::BindingKind::SampledImage});
    slots.push_back({9, gpu::BindingKind::StorageImage});
    slots.push_back({15, gpu::BindingKind::StorageBuffer});
    return gpu::ComputePipeline::create(ctx, spirv.value(), slots);
  }));
  if (!display_range_params) {
    IFO_TRY(made, gpu::Buffer::create(ctx, sizeof(RangeParamsGpu), VK_BUFFER_USAGE_STORAGE_BUFFER_BIT, true));
    display_range_params = std::move(made);
  }
  graph::PassDesc pass;
  pass.name = kDisplayRangesPass;
  pass.inputs = shown;
  pass.outputs = {kDisplayRanges};
  pass.param_hash = graph::hash_bytes(&p, sizeof p, shown.size());
  const int n = int(shown.size());
  pass.bind_outputs = [&I, n]() -> Result<uint64_t> { return I.bind_image(kDisplayRanges, VK_FORMAT_R32G32_SFLOAT, n, 1); };
  pass.execute = [&I, inputs = pass.inputs, p, n, pipeline]() -> Status {
    std::vector<gpu::BindingValue> v;
    I.bind_images(v, inputs, inputs.size());
    gpu::Image& ranges = I.image(kDisplayRanges, VK_FORMAT_R32G32_SFLOAT, n, 1);
    I.ready(ranges);
    v.push_back({9, gpu::BindingKind::StorageImage, ranges.view(), VK_NULL_HANDLE, VK_IMAGE_LAYOUT_GENERAL});
    v.push_back(Renderer::Impl::host_params(I.display_range_params, p));
    IFO_TRY_STATUS(pipeline->dispatch(I.cb, I.arena, v, uint32_t(n), 1, 1));
    I.wrote();
    return Ok{};
  };
  graph_.add_pass(std::move(pass));
  return Ok{};
}

}  // namespace interfero::render
