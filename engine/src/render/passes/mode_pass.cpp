// The modes' own passes as graph passes: add_mode_passes declares one a pass a mode's plan added
// (its pipeline, compiled per frame size; its inputs and outputs; the hash of its source,
// parameters, sizes and the frame), and ModePass executes it: its inputs sampled, its outputs as
// storage images, the frame (ifo_frame.glsl) at binding 14 and its parameters at 15.
#include "../renderer_impl.hpp"

namespace interfero::render {

namespace {
struct ModePass {
  Renderer::Impl& I;
  IfoPlanBuilder::Pass mp;
  gpu::ComputePipeline* pipeline;
  int OW, OH;
  FrameUniformGpu fu;
  Status execute();
};
}  // namespace

// 3. The modes' own passes. Each sees the frame (ifo_frame.glsl) at binding 14, and an input named
// "volume" is the volume itself (sampler3D, trilinear), for modes that bring their own ray loop.
Status Renderer::Impl::add_mode_passes(graph::FrameGraph& graph_, const FrameSettings& s, const FrameGeometry& geo,
                                       std::vector<IfoPlanBuilder>& plans) {
  Impl& I = *this;
  const auto& extent = geo.extent;
  const double min_spacing = geo.min_spacing;
  const scene::RayBasis& basis = geo.basis;
  FrameUniformGpu fu{};
  put_frame_common(fu, basis, extent, s.step_voxels * min_spacing, reference_length(s, min_spacing), I.volume->norm());
  put3(fu.background, glm::dvec3(s.background[0], s.background[1], s.background[2]), 1.0f);
  fu.size[0] = s.width;
  fu.size[1] = s.height;
  const uint64_t frame_hash = graph::hash_bytes(&fu, sizeof fu);
  for (auto& b : plans)
    for (auto& mp : b.passes) {
      const int OW = mp.out_w ? int(mp.out_w) : s.width, OH = mp.out_h ? int(mp.out_h) : s.height;
      auto pipe = I.pipelines.pass(mp, s.width, s.height, OW, OH, I.force_float_float, I.frames);
      if (!pipe) return pipe.error();
      gpu::ComputePipeline* pipeline = pipe.value();
      graph::PassDesc pass;
      pass.name = mp.name;
      pass.inputs = mp.inputs;
      pass.outputs = mp.outputs;
      uint64_t h = graph::hash_bytes(mp.params.data(), mp.params.size());
      h = graph::hash_bytes(mp.source.data(), mp.source.size(), h);
      h = graph::hash_bytes(&s.width, sizeof s.width, h);
      h = graph::hash_bytes(&s.height, sizeof s.height, h);
      h = graph::hash_bytes(&OW, sizeof OW, graph::hash_bytes(&OH, sizeof OH, h));
      pass.param_hash = h ^ frame_hash ^ I.pipelines.stamp();
      pass.bind_outputs = [&I, mp, OW, OH]() -> Result<uint64_t> {
        uint64_t token = 0;
        for (size_t o = 0; o < mp.outputs.size(); ++o) {
          IFO_TRY(g, I.bind_image(mp.outputs[o], pass_format(mp.formats[o]), OW, OH));
          token = graph::hash_bytes(&g, sizeof g, token);
        }
        return token;
      };
      auto run = std::make_shared<ModePass>(ModePass{I, mp, pipeline, OW, OH, fu});
      pass.execute = [run]() { return run->execute(); };
      graph_.add_pass(std::move(pass));
    }
  return Ok{};
}

Status ModePass::execute() {
  std::vector<gpu::BindingValue> v;
  uint32_t binding = 0;
  for (const auto& in : mp.inputs) {
    if (in == "volume") {
      v.push_back({binding++, gpu::BindingKind::SampledImage, I.volume->image(0).view(), I.linear.handle(),
                   VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL});
      continue;
    }
    gpu::Image* im = I.images.find(in);
    IFO_CHECK(im, "pass {} input {} has no image", mp.name, in);
    I.ready(*im);
    v.push_back({binding++, gpu::BindingKind::SampledImage, im->view(), I.nearest.handle(),
                 VK_IMAGE_LAYOUT_GENERAL});
  }
  for (size_t o = 0; o < mp.outputs.size(); ++o) {
    gpu::Image& out = I.image(mp.outputs[o], pass_format(mp.formats[o]), OW, OH);
    I.ready(out);
    v.push_back({binding++, gpu::BindingKind::StorageImage, out.view(), VK_NULL_HANDLE, VK_IMAGE_LAYOUT_GENERAL});
  }
  gpu::BindingValue frame{14, gpu::BindingKind::UniformBuffer};
  frame.buffer = I.uniforms.handle();
  frame.offset = I.push_uniform(&fu, sizeof fu);
  frame.range = sizeof fu;
  v.push_back(frame);
  if (!mp.params.empty()) {
    gpu::BindingValue ubo{15, gpu::BindingKind::UniformBuffer};
    ubo.buffer = I.uniforms.handle();
    ubo.offset = I.push_uniform(mp.params.data(), mp.params.size());
    ubo.range = mp.params.size();
    v.push_back(ubo);
  }
  IFO_TRY_STATUS(pipeline->dispatch(I.cb, I.arena, v, uint32_t(OW + 7) / 8, uint32_t(OH + 7) / 8, 1));
  I.wrote();
  return Ok{};
}


}  // namespace interfero::render
