#include "pipeline_cache.hpp"

#include <interfero/core/paths.hpp>
#include <interfero/graph/frame_graph.hpp>
#include <interfero/plugin/mode_abi.h>
#include <interfero/render/channel_program.hpp>

#include <algorithm>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

namespace interfero::render {

namespace {

// The modes' passes are compiled per frame size (IFO_WIDTH/IFO_HEIGHT), so every window size and
// reduced drag size makes one, and the ray cast per variant (channels, segment counts, flags). On
// lavapipe a compiled pipeline holds about 3-5 MB of host memory (its JIT code), so the cap is what
// bounds a long session's growth: 16 of each covers the four sizes of a drag for a few lenses'
// passes. (The display ranges' one pipeline needs no cap.)
size_t cap(PipelineCache::Kind kind) {
  switch (kind) {
    case PipelineCache::Kind::RayCast:
    case PipelineCache::Kind::Pass: return 16;
    case PipelineCache::Kind::Composite: return 4;
    case PipelineCache::Kind::DisplayRange: return SIZE_MAX;
  }
  return SIZE_MAX;
}

}  // namespace

PipelineCache::PipelineCache(gpu::Context& ctx) : ctx_(ctx), compiler_({shader_dir()}) {}

void PipelineCache::trim(uint64_t frame) {
  for (auto& [kind, cache] : caches_)
    while (cache.size() > cap(kind)) {
      auto oldest = std::min_element(cache.begin(), cache.end(),
                                     [](const auto& a, const auto& b) { return a.second.last_used < b.second.last_used; });
      // (never what `frame` itself used: a frame of more passes than the cap would compile them
      // all again every frame)
      if (oldest->second.last_used == frame) break;
      cache.erase(oldest);
    }
}

size_t PipelineCache::size() const {
  size_t n = 0;
  for (const auto& [kind, cache] : caches_)
    if (kind != Kind::DisplayRange) n += cache.size();
  return n;
}

void PipelineCache::set_override_dir(const std::filesystem::path& dir) {
  override_dir_ = dir;
  override_compiler_ =
      dir.empty() ? nullptr : std::make_unique<gpu::ShaderCompiler>(std::vector<std::filesystem::path>{dir, shader_dir()});
}

void PipelineCache::scan() {
  stamp_ = 0;
  if (override_dir_.empty()) return;
  std::error_code ec;
  for (const auto& e : std::filesystem::directory_iterator(override_dir_, ec)) {
    const std::string name = e.path().filename().string();
    const auto t = e.last_write_time(ec).time_since_epoch().count();
    const auto size = e.is_regular_file(ec) ? e.file_size(ec) : 0;
    stamp_ = graph::hash_bytes(name.data(), name.size(), stamp_ ^ uint64_t(t) ^ (uint64_t(size) << 20));
  }
}

Result<gpu::ComputePipeline*> PipelineCache::ray_cast(const ChannelProgram& prog, size_t channels,
                                                      const RayCastVariant& variant, uint64_t frame) {
  const uint32_t flags = uint32_t(variant.step_is_ref) | (uint32_t(variant.bare) << 1) | (uint32_t(variant.slab) << 2) |
                         (uint32_t(variant.skip) << 3) | (uint32_t(variant.brick_axis + 1) << 4);
  const uint64_t key = graph::hash_bytes(prog.glsl.data(), prog.glsl.size(), graph::hash_bytes(&flags, sizeof flags)) ^
                       (uint64_t(prog.params.size()) << 40);
  return get(Kind::RayCast, key, frame, [&]() -> Result<gpu::ComputePipeline> {
    RayCastVariant v = variant;
    v.float64 = ctx_.has_float64();
    const std::string src = ray_cast_source(prog, channels, v);
    auto spirv = compiler_.compile_compute({"ray cast (ray_head.glsl + channels + ray_loop.glsl)", src}, {});
    if (!spirv) return spirv.error();
    std::vector<gpu::BindingSlot> slots = {{0, gpu::BindingKind::SampledImage},
                                           {2, gpu::BindingKind::UniformBuffer},
                                           {7, gpu::BindingKind::UniformBuffer}};
    for (size_t i = 0; i < channels; ++i) slots.push_back({uint32_t(kFirstOutputBinding + i), gpu::BindingKind::StorageImage});
    if (v.skip) slots.push_back({6, gpu::BindingKind::StorageBuffer});
    return gpu::ComputePipeline::create(ctx_, spirv.value(), slots);
  });
}

Result<gpu::ComputePipeline*> PipelineCache::pass(const IfoPlanBuilder::Pass& pass, int w, int h, int ow, int oh,
                                                  bool force_float_float, uint64_t frame) {
  const int shape[7] = {w, h, ow, oh, int(pass.inputs.size()), int(pass.outputs.size() + 100 * !pass.params.empty()),
                        int(force_float_float)};
  const uint64_t key =
      graph::hash_bytes(shape, sizeof shape, graph::hash_bytes(pass.source.data(), pass.source.size())) ^ stamp_;
  return get(Kind::Pass, key, frame, [&]() -> Result<gpu::ComputePipeline> {
    std::string source = pass.source;
    if (!override_dir_.empty()) {
      const auto file = override_dir_ / std::filesystem::path(pass.source_name).filename();
      std::error_code ec;
      if (std::filesystem::is_regular_file(file, ec) && file.extension() == ".comp") {
        std::ifstream f(file);
        source.assign(std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>());
      }
    }
    // IFO_HAS_FLOAT64: the device has shaderFloat64 (enabled on the context), so a pass may take
    // its last digits in double; IFO_FORCE_FLOAT_FLOAT asks for the float-float fallback instead
    // (tests of that path on a device with float64).
    std::map<std::string, std::string> defines = {{"IFO_ABI_VERSION", std::to_string(IFO_MODE_ABI_VERSION)},
                                                  {"IFO_WIDTH", std::to_string(w)},
                                                  {"IFO_HEIGHT", std::to_string(h)},
                                                  {"IFO_OUT_WIDTH", std::to_string(ow)},
                                                  {"IFO_OUT_HEIGHT", std::to_string(oh)}};
    if (ctx_.has_float64()) defines["IFO_HAS_FLOAT64"] = "1";
    if (force_float_float) defines["IFO_FORCE_FLOAT_FLOAT"] = "1";
    gpu::ShaderCompiler& compiler = override_compiler_ ? *override_compiler_ : compiler_;
    auto spirv = compiler.compile_compute({pass.source_name, source}, defines);
    if (!spirv) return spirv.error();
    std::vector<gpu::BindingSlot> slots;
    uint32_t b = 0;
    for (size_t i = 0; i < pass.inputs.size(); ++i) slots.push_back({b++, gpu::BindingKind::SampledImage});
    for (size_t i = 0; i < pass.outputs.size(); ++i) slots.push_back({b++, gpu::BindingKind::StorageImage});
    slots.push_back({14, gpu::BindingKind::UniformBuffer});  // IfoFrame (ifo_frame.glsl)
    if (!pass.params.empty()) slots.push_back({15, gpu::BindingKind::UniformBuffer});
    return gpu::ComputePipeline::create(ctx_, spirv.value(), slots);
  });
}

}  // namespace interfero::render
