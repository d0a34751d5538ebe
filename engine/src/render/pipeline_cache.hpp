#pragma once
// The renderer's compiled pipelines, kept per kind and keyed by what shapes them, the least recently
// used dropped first; the shader compiler; and the shader hot reload (a mode writer's edit-see
// loop: files in the override folder replace a mode pass's source of the same name and are searched
// first for includes; any edit there recompiles every pass). Private to engine/src/render.
#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>

#include <interfero/core/error.hpp>
#include <interfero/gpu/compute_pipeline.hpp>
#include <interfero/gpu/context.hpp>
#include <interfero/gpu/shader_compiler.hpp>
#include <interfero/render/plan_host.hpp>
#include <interfero/render/channel_program.hpp>

namespace interfero::render {

class PipelineCache {
 public:
  enum class Kind { RayCast, Pass, Composite, DisplayRange };

  explicit PipelineCache(gpu::Context& ctx);

  // The pipeline held for `kind` under `key`, or the one `make` compiles, kept from now on (marked
  // used in `frame`).
  template <class Make>
  Result<gpu::ComputePipeline*> get(Kind kind, uint64_t key, uint64_t frame, Make&& make) {
    auto& cache = caches_[kind];
    if (auto it = cache.find(key); it != cache.end()) {
      it->second.last_used = frame;
      return &it->second.pipeline;
    }
    IFO_TRY(made, make());
    auto [it, _] = cache.emplace(key, Cached{std::move(made), frame});
    return &it->second.pipeline;
  }
  // The fused loop for a cast's channels: ray_head.glsl, the channels' hooks and glue, ray_loop.glsl.
  Result<gpu::ComputePipeline*> ray_cast(const ChannelProgram& prog, size_t channels, const RayCastVariant& variant,
                                         uint64_t frame);
  // A mode's own pass at these sizes (the layout depends on the input and output counts, the
  // defines on the sizes).
  Result<gpu::ComputePipeline*> pass(const IfoPlanBuilder::Pass& pass, int w, int h, int ow, int oh, bool force_float_float,
                                     uint64_t frame);
  // Drops the least recently used beyond each kind's cap, never one `frame` used.
  void trim(uint64_t frame);
  size_t size() const;

  gpu::ShaderCompiler& compiler() { return compiler_; }
  // Hot reload: `dir` (empty: none) searched before the shader folder; scan() before each frame
  // notes whether anything in it changed (stamp(), in the passes' parameters: they run again).
  void set_override_dir(const std::filesystem::path& dir);
  void scan();
  uint64_t stamp() const { return stamp_; }

 private:
  struct Cached {
    gpu::ComputePipeline pipeline;
    uint64_t last_used = 0;  // the frame count when a frame last used it
  };
  gpu::Context& ctx_;
  gpu::ShaderCompiler compiler_;
  std::filesystem::path override_dir_;
  std::unique_ptr<gpu::ShaderCompiler> override_compiler_;
  uint64_t stamp_ = 0;  // hash of the override folder's file names, sizes and times
  std::map<Kind, std::map<uint64_t, Cached>> caches_;
};

}  // namespace interfero::render
