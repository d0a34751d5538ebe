#pragma once
// The renderer: turns a scene state into one image per mode. Each frame every mode plans (asks for
// channels over its region, adds passes, names its image); the renderer merges all channel requests
// of a region into one ray-cast pass, builds the frame graph, culls, runs what is stale, reads back.

#include <array>
#include <filesystem>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include <interfero/core/error.hpp>
#include <interfero/gpu/compute_pipeline.hpp>
#include <interfero/gpu/context.hpp>
#include <interfero/gpu/resources.hpp>
#include <interfero/gpu/shader_compiler.hpp>
#include <interfero/graph/frame_graph.hpp>
#include <interfero/plugin/mode_registry.hpp>
#include <interfero/render/volume_texture.hpp>
#include <interfero/scene/camera.hpp>
#include <interfero/scene/index_map.hpp>
#include <interfero/scene/slicer.hpp>

#include <optional>
#include <interfero/scene/transfer_function.hpp>
#include <interfero/scene/volume.hpp>

namespace interfero::render {

// How piecewise-linear channels (the OPD's index map, the X-ray example's attenuation) integrate
// along a ray: at each segment's midpoint like every channel, or exactly (the trilinear field's
// integral through the map, engine/shaders/pl_exact.glsl; docs/numerics.md).
enum class Integrator { Midpoint, Exact };

struct FrameSettings {
  int width = 640, height = 480;
  scene::Camera camera;
  double step_voxels = 1.0;  // in voxels of the smallest spacing
  Integrator integrator = Integrator::Midpoint;
  std::array<double, 3> background{0, 0, 0};
  // Front-to-back compositing stops once the accumulated opacity reaches this.
  double termination_alpha = 0.999;
  // Benchmark ceiling: the ray loop only samples the volume (no transfer function, no early
  // termination); the DVR colour channel then holds (sum of samples, path length, 0, 0).
  bool bare_sampling = false;
  // Empty-space skipping (ray_loop.glsl, SKIP_EMPTY): exact, so off only to compare against.
  bool skip_empty = true;
  // The specimen slicer: only the slab is integrated, for every channel.
  std::optional<scene::Slab> slab;
};

struct ExtraChannel {
  std::string name, unit;
  std::vector<float> values;  // width * height, row-major, rows going down
  // A compensated channel's remainder (IFO_CHANNEL_COMPENSATED_OUTPUT): the value is values + low,
  // added in double; empty otherwise.
  std::vector<float> low;
  // Pixel i's value, both words added in double.
  double value(size_t i) const { return double(values[i]) + (i < low.size() ? double(low[i]) : 0.0); }
};

struct ModeImage {
  std::string mode;
  std::string instance;  // unique in the frame: the mode's name, or "<mode>@lens<k>"
  IfoRegion region{IFO_REGION_FULL, 0, 0, 1, 1, 0};
  int width = 0, height = 0;
  std::vector<float> rgba;  // linear, 4 per pixel
  float display_lo = 0, display_hi = 1;
  std::vector<ExtraChannel> extra;
  std::map<std::string, double> scalars;  // e.g. the wavelength an automatic rule chose
  std::string params_json;  // the mode's effective parameters
};

// What the renderer holds between frames (render/resource_pool.hpp): bounded by what the last
// frames used, whatever the lens positions and frame sizes before them.
struct ResourceStats {
  size_t images = 0, buffers = 0;  // frame-graph images and read-back buffers allocated
  uint64_t image_bytes = 0, buffer_bytes = 0;
  size_t pipelines = 0;      // compiled ray-cast and pass pipelines
  size_t graph_records = 0;  // the frame graph's per-pass and per-resource state
};

class Renderer {
 public:
  static Result<std::unique_ptr<Renderer>> create(gpu::Context& ctx);
  ~Renderer();

  // Bricks (render/volume_texture.hpp): the budget applies from the next set_volume on.
  void set_brick_budget(const BrickBudget& budget);
  // Mode passes that take digits in double where the device has shaderFloat64 take their
  // float-float fallback instead (IFO_FORCE_FLOAT_FLOAT): so a device with float64 tests that path.
  void force_float_float(bool on);
  // Shader hot reload for the modes' passes: a `.comp` file in `dir` named like a pass's source
  // replaces it, and `dir` is searched first for includes (e.g. interfere_pass.glsl); an edit there
  // recompiles on the next frame, and a compile error is that frame's error (file and line).
  void set_shader_override_dir(const std::filesystem::path& dir);
  Status set_volume(const scene::Volume& volume, const scene::VolumeStats& stats);
  // How the current volume sits on the device (null before set_volume), and how many brick uploads
  // streaming has done so far.
  const DevicePlan* device_plan() const;
  uint64_t brick_uploads() const;
  void set_transfer_function(const scene::TransferFunction& tf);
  void set_index_map(const scene::IndexMap& map);
  // Instantiates a mode with its parameter object (JSON text). Input errors name the JSON path
  // below `$.modes.<name>`.
  Status add_mode(const plugin::LoadedMode& mode, const std::string& params_json);
  // A mode shown only inside a screen region (a lens), normalised image coordinates.
  Status add_mode(const plugin::LoadedMode& mode, const std::string& params_json, const IfoRegion& region);
  void clear_modes();

  // Renders every mode added, in the order added.
  Result<std::vector<ModeImage>> render(const FrameSettings& settings);

  // Where the full-frame modes' channels can add something: the cells of the empty-space grid where
  // one of their empty maps is non-zero (a channel without one occupies the whole box), or nothing
  // when every cell is empty. The framing keeps the cells with 9 or more of their 26 neighbours
  // occupied, in connected groups of at least 4 cells and 1 % of the largest: the specimen, not the
  // medium's noise spikes (renderer.cpp says why). Host work only: the
  // modes plan, nothing runs. The default orbit camera frames it (lenses are left out: they show a
  // region of this frame).
  struct Occupied {
    glm::dvec3 lo{0}, hi{0};          // the kept cells' bounding box (world)
    std::vector<glm::dvec3> corners;  // the corners of the kept cells on the occupancy's surface
    size_t left_out = 0;              // occupied cells in groups too small to frame
  };
  Result<std::optional<Occupied>> occupied_extent(const FrameSettings& settings);

  ResourceStats resource_stats() const;

  graph::FrameGraph& graph() { return graph_; }
  gpu::Context& context() { return ctx_; }

  struct Impl;

 private:
  explicit Renderer(gpu::Context& ctx);
  gpu::Context& ctx_;
  graph::FrameGraph graph_;
  std::unique_ptr<Impl> impl_;
};

}  // namespace interfero::render
