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
#include <interfero/render/render_counters.hpp>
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
  // What one voxel is in the scene's voxel-relative parameters (the transfer function's opacity per
  // voxel, a DICVR shear in voxels: IfoFrameInfo::min_spacing, ifo_inv_ref_length()), length units;
  // 0: the volume's smallest spacing. A coarse level of a pyramid renders with the full
  // resolution's, so that it shows the same specimen, only sampled more coarsely (the step stays in
  // the level's own voxels).
  double reference_length = 0;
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
// Focus+context on the device: the lens compositor's look (composite.hpp has its CPU reference).
struct CompositeOptions {
  bool outline = true;
  float outline_rgb[3] = {1.0f, 1.0f, 1.0f};
  double outline_px = 1.0;  // half width of the outline, pixels
};

// What a frame brings back to the host, and whether the lenses are composited on the device.
struct FrameOutputs {
  // Whose colour and extra channels are read back (ModeImage::rgba and ::extra; the others' stay
  // empty): every image, the full-frame ones (not the lenses'), or none. A mode's scalars (the
  // automatic wavelength) always come back: a few bytes.
  enum class Images { All, FullFrame, None };
  Images images = Images::All;
  // The lens compositor (engine/shaders/composite.comp) as the frame's last graph pass: the image
  // `context` (an index into the images, in the order the modes were added; -1: the first full-frame
  // one) with every lens image over it, in order. At most kMaxCompositeLenses lenses.
  bool composite = false;
  int context = -1;
  bool read_composite = false;  // its linear RGBA32F to the host (Frame::composite)
  CompositeOptions composite_options;
  // The display image (composite_display) holds B, G, R, A in its R8G8B8A8 texels: a B8G8R8A8
  // swapchain copies it as it is. (A blit that converts the channel order cost lavapipe a JIT-compiled
  // shader and about 0.5 MB of resident memory every frame, measured 2026-12-18.)
  bool display_bgra = false;
  // Per image (in the order added): display ranges that replace the modes' own in the composite
  // (the PNG auto-contrast); empty: the modes' own.
  std::vector<std::array<float, 2>> display_ranges;
  // The composite's display ranges found on the device instead (engine/shaders/display_range.comp):
  // percentiles [lo, hi] (%) of each image's luminance over its region, every second pixel each
  // way; an image flat over its region keeps its mode's range. Frame::display_ranges brings them
  // back. (The viewer's contrast: the PNG auto-contrast's rule without reading the images back.)
  std::optional<std::array<float, 2>> auto_display_range;
};
inline constexpr size_t kMaxCompositeLenses = 8;

// One rendered frame: the modes' images, and the composite when it was read back (linear RGBA,
// display-normalised, width x height, rows going down).
struct Frame {
  std::vector<ModeImage> images;
  std::vector<float> composite;
  // With FrameOutputs::auto_display_range: the range each composited image was shown with, the
  // context first, then the lenses in order.
  std::vector<std::array<float, 2>> display_ranges;
};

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
  // Told as the next set_volume's texels reach the device (render/volume_texture.hpp); empty: one
  // upload, nothing told.
  void set_upload_progress(UploadProgress progress);
  // Mode passes that take digits in double where the device has shaderFloat64 take their
  // float-float fallback instead (IFO_FORCE_FLOAT_FLOAT): so a device with float64 tests that path.
  void force_float_float(bool on);
  // Shader hot reload for the modes' passes: a `.comp` file in `dir` named like a pass's source
  // replaces it, and `dir` is searched first for includes (e.g. interfere_pass.glsl); an edit there
  // recompiles on the next frame, and a compile error is that frame's error (file and line).
  void set_shader_override_dir(const std::filesystem::path& dir);
  // The volume to render. A streamed volume (device_plan()->streamed) is read again whenever a
  // brick is uploaded: given by its owner, the renderer shares it (no copy); given by reference, the
  // renderer keeps a copy of its voxels (volume_own_bytes()). A resident one is not kept.
  Status set_volume(std::shared_ptr<const scene::Volume> volume, const scene::VolumeStats& stats);
  Status set_volume(const scene::Volume& volume, const scene::VolumeStats& stats);
  uint64_t volume_own_bytes() const;
  // How the current volume sits on the device (null before set_volume), and how many brick uploads
  // streaming has done so far.
  const DevicePlan* device_plan() const;
  // Counts and times summed over every frame so far (the benchmark's and the tests').
  RenderCounters counters() const;
  void set_transfer_function(const scene::TransferFunction& tf);
  void set_index_map(const scene::IndexMap& map);
  // Instantiates a mode with its parameter object (JSON text). Input errors name the JSON path
  // below `$.modes.<name>`.
  Status add_mode(const plugin::LoadedMode& mode, const std::string& params_json);
  // A mode shown only inside a screen region (a lens), normalised image coordinates.
  Status add_mode(const plugin::LoadedMode& mode, const std::string& params_json, const IfoRegion& region);
  void clear_modes();

  // Renders every mode added, in the order added, and reads every image back.
  Result<std::vector<ModeImage>> render(const FrameSettings& settings);
  // The same with a choice of what is read back and the lens compositor on the device.
  Result<Frame> render(const FrameSettings& settings, const FrameOutputs& outputs);
  // The last composite rendered (FrameOutputs::composite), sRGB-encoded RGBA8 (R8G8B8A8_UNORM) on the
  // device, the frame's size, for presenting; null before one. Valid until the next render; the
  // caller may record a transition of it (gpu::Image tracks the layout) and the next frame takes it
  // back.
  gpu::Image* composite_display();

  // Where the full-frame modes' channels can add something: the cells of the empty-space grid where
  // one of their empty maps is non-zero (a channel without one occupies the whole box). Host work
  // only: the modes plan, nothing runs. What an application frames from them is its own rule
  // (app/framing.hpp: the specimen, not the medium's noise; lenses are left out, they show a
  // region of this frame).
  struct OccupiedCells {
    std::array<int64_t, 3> cells{0, 0, 0};  // the grid, cells along x, y, z
    std::array<int64_t, 3> dims{0, 0, 0};   // the volume's voxels (the last cell ends at its face)
    std::array<double, 3> spacing{1, 1, 1}; // world units per voxel
    int64_t cell_voxels = 0;                // a cell's edge, voxels
    std::vector<uint8_t> occupied;          // 1 where occupied, x fastest
  };
  Result<OccupiedCells> occupied_cells(const FrameSettings& settings);

  ResourceStats resource_stats() const;

  // What the frame graph ran, cached and culled (the tests count executions by it); read only: the
  // renderer alone declares and runs passes.
  const graph::FrameGraph& graph() const { return graph_; }
  gpu::Context& context() { return ctx_; }

  // (declared here so that the passes in engine/src/render name it; complete only there)
  struct Impl;

 private:
  Status set_volume(const scene::Volume& volume, const scene::VolumeStats& stats,
                    std::shared_ptr<const scene::Volume> owner);
  explicit Renderer(gpu::Context& ctx);
  gpu::Context& ctx_;
  graph::FrameGraph graph_;
  std::unique_ptr<Impl> impl_;
};

}  // namespace interfero::render
