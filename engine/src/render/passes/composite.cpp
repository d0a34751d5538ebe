// The lens compositor as the frame's last graph pass (engine/shaders/composite.comp): the context
// image with the lens images over it, on the device, so that a viewer presents it without reading
// the modes' images back. render/composite.cpp is its CPU reference.
#include "../renderer_impl.hpp"

#include <interfero/core/paths.hpp>

#include <cstring>

namespace interfero::render {

namespace {

// std430 mirror of CompositeParams in composite.comp.
// (the lens count and the flags are compiled in, the frame's size is the output image's)
struct CompositeParamsGpu {
  float outline[4];
  float context_range[4];
  float region[kMaxCompositeLenses][4];
  float look[kMaxCompositeLenses][4];  // kind, feather, lo, hi
};

}  // namespace

Status Renderer::Impl::add_composite(graph::FrameGraph& graph_, const FrameSettings& s,
                                     const std::vector<IfoPlanBuilder>& plans, const FrameOutputs& out) {
  Impl& I = *this;
  int context = out.context;
  if (context < 0)
    for (size_t m = 0; m < modes.size() && context < 0; ++m)
      if (modes[m].region.kind == IFO_REGION_FULL) context = int(m);
  if (context < 0 || size_t(context) >= plans.size())
    return internal_error("composite: no full-frame mode to lay the lenses over");
  std::vector<size_t> lenses;
  for (size_t m = 0; m < modes.size(); ++m)
    if (int(m) != context && modes[m].region.kind != IFO_REGION_FULL) lenses.push_back(m);
  if (lenses.size() > kMaxCompositeLenses)
    return input_error(fmt::format("{} lenses: the compositor lays at most {} over the context mode", lenses.size(),
                                   kMaxCompositeLenses));
  auto range = [&](size_t m) -> std::array<float, 2> {
    if (out.display_ranges.size() == plans.size()) return out.display_ranges[m];
    return {plans[m].output->lo, plans[m].output->hi};
  };
  const bool auto_range = out.auto_display_range.has_value();
  const int32_t flags = (out.composite_options.outline ? 1 : 0) | (out.display_bgra ? 2 : 0) | (auto_range ? 4 : 0);
  if (auto_range) {
    // The ranges on the device, from the images to be composited (context first), over their regions.
    std::vector<std::string> shown = {plans[size_t(context)].output->color};
    std::vector<IfoRegion> regions = {modes[size_t(context)].region};
    std::vector<std::array<float, 2>> own = {range(size_t(context))};
    for (size_t m : lenses) {
      shown.push_back(plans[m].output->color);
      regions.push_back(modes[m].region);
      own.push_back(range(m));
    }
    IFO_TRY_STATUS(add_display_ranges(graph_, shown, regions, own, *out.auto_display_range));
  }
  CompositeParamsGpu p{};
  for (int c = 0; c < 3; ++c) p.outline[c] = out.composite_options.outline_rgb[c];
  p.outline[3] = float(out.composite_options.outline_px);
  const auto cr = range(size_t(context));
  p.context_range[0] = cr[0];
  p.context_range[1] = cr[1];
  for (size_t k = 0; k < lenses.size(); ++k) {
    const IfoRegion& g = modes[lenses[k]].region;
    const auto lr = range(lenses[k]);
    const float region[4] = {g.x0, g.y0, g.x1, g.y1}, look[4] = {float(g.kind), g.feather, lr[0], lr[1]};
    std::copy(region, region + 4, p.region[k]);
    std::copy(look, look + 4, p.look[k]);
  }
  // One pipeline per lens count and flags, which the shader takes as constants: its loops unroll,
  // and a pixel of a frame without lenses does no lens work at all. (Measured on lavapipe,
  // 2026-12-18: a λ change on screen in 77 ms with the counts read from the buffer, 40 with them
  // compiled in.) The frame's size it takes from its output image, so that a drag's reduced sizes
  // compile nothing more.
  const int32_t shape[2] = {int32_t(lenses.size()), flags};
  const uint64_t key = graph::hash_bytes(shape, sizeof shape);
  IFO_TRY(pipeline, pipelines.get(PipelineCache::Kind::Composite, key, frames, [&]() -> Result<gpu::ComputePipeline> {
    const std::map<std::string, std::string> defines = {{"IFO_LENSES", std::to_string(lenses.size())},
                                                        {"IFO_FLAGS", std::to_string(flags)}};
    auto spirv = pipelines.compiler().compile_compute_file(shader_dir() / "composite.comp", defines);
    if (!spirv) return spirv.error();
    std::vector<gpu::BindingSlot> slots;
    for (uint32_t b = 0; b <= kMaxCompositeLenses; ++b) slots.push_back({b, gpu::BindingKind::SampledImage});
    slots.push_back({9, gpu::BindingKind::StorageImage});
    slots.push_back({10, gpu::BindingKind::StorageImage});
    if (flags & 4) slots.push_back({11, gpu::BindingKind::SampledImage});
    slots.push_back({15, gpu::BindingKind::StorageBuffer});
    return gpu::ComputePipeline::create(ctx, spirv.value(), slots);
  }));
  if (!composite_params) {
    IFO_TRY(made, gpu::Buffer::create(ctx, sizeof(CompositeParamsGpu), VK_BUFFER_USAGE_STORAGE_BUFFER_BIT, true));
    composite_params = std::move(made);
  }
  graph::PassDesc pass;
  pass.name = kCompositePass;
  pass.inputs.push_back(plans[size_t(context)].output->color);
  for (size_t m : lenses) pass.inputs.push_back(plans[m].output->color);
  if (auto_range) pass.inputs.push_back(kDisplayRanges);
  pass.outputs = {kCompositeImage, kCompositeDisplay};
  pass.param_hash = graph::hash_bytes(&p, sizeof p, key);
  const int W = s.width, H = s.height;
  pass.bind_outputs = [&I, W, H]() -> Result<uint64_t> {
    IFO_TRY(a, I.bind_image(kCompositeImage, VK_FORMAT_R32G32B32A32_SFLOAT, W, H));
    IFO_TRY(b, I.bind_image(kCompositeDisplay, VK_FORMAT_R8G8B8A8_UNORM, W, H));
    return graph::hash_bytes(&b, sizeof b, a);
  };
  const size_t n_images = 1 + lenses.size();
  pass.execute = [&I, inputs = pass.inputs, p, W, H, pipeline, auto_range, n_images]() -> Status {
    std::vector<gpu::BindingValue> v;
    I.bind_images(v, inputs, n_images);
    if (auto_range) {
      gpu::Image* ranges = I.images.find(kDisplayRanges);
      IFO_CHECK(ranges, "the composite's display ranges have no image");
      I.ready(*ranges);
      v.push_back({11, gpu::BindingKind::SampledImage, ranges->view(), I.nearest.handle(), VK_IMAGE_LAYOUT_GENERAL});
    }
    gpu::Image& composed = I.image(kCompositeImage, VK_FORMAT_R32G32B32A32_SFLOAT, W, H);
    gpu::Image& display = I.image(kCompositeDisplay, VK_FORMAT_R8G8B8A8_UNORM, W, H);
    I.ready(composed);
    I.ready(display);
    v.push_back({9, gpu::BindingKind::StorageImage, composed.view(), VK_NULL_HANDLE, VK_IMAGE_LAYOUT_GENERAL});
    v.push_back({10, gpu::BindingKind::StorageImage, display.view(), VK_NULL_HANDLE, VK_IMAGE_LAYOUT_GENERAL});
    // (a storage buffer, not a uniform block: lavapipe 22.3 inlines a uniform block's values that
    // branches read into the shader and compiles it again whenever they are rebound, which cost a
    // JIT compile and ~0.3 MB of resident memory every frame, measured 2026-12-18)
    v.push_back(Renderer::Impl::host_params(I.composite_params, p));
    IFO_TRY_STATUS(pipeline->dispatch(I.cb, I.arena, v, uint32_t(W + 7) / 8, uint32_t(H + 7) / 8, 1));
    I.wrote();
    return Ok{};
  };
  graph_.add_pass(std::move(pass));
  return Ok{};
}

}  // namespace interfero::render
