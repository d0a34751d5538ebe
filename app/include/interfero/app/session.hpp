#pragma once
// What every subcommand that renders shares: options, the scene with the command line's overrides
// applied, the device, the loaded modes and the renderer.

#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <interfero/core/collective.hpp>
#include <interfero/core/error.hpp>
#include <interfero/gpu/context.hpp>
#include <interfero/io/read_progress.hpp>
#include <interfero/plugin/mode_registry.hpp>
#include <interfero/render/renderer.hpp>
#include <interfero/app/medium.hpp>
#include <interfero/app/scene_file.hpp>

namespace interfero::app {

struct GlobalOptions {
  bool validate = false;
  std::string device;
  std::string log_level = "info";
};

struct RenderOptions {
  std::string scene_file;
  // A scene's text given directly (the Python module), instead of a file; relative paths in it are
  // relative to the working folder.
  std::string scene_json;
  std::string volume_file;
  // A volume given in memory (the Python module: a numpy array, its voxels borrowed where they lie
  // as the engine keeps them), instead of the scene's file; `volume_label` names it in the log.
  std::shared_ptr<scene::Volume> volume;
  std::string volume_label;
  std::vector<std::string> modes;
  std::string size;  // "WxH"
  std::string view;  // "+z" etc.
  std::string nonfinite;  // "", "error", "zero"
  std::string channel;    // a multi-channel image's channel: "", an index, R, G, B
  int time = -1;          // an OME-Zarr store's time point (-1: the first)
  double map_above_mb = -1;  // raw files larger than this are mapped, not read (io::VolumeReadOptions); < 0: the default
  std::string storage;    // "", "auto" (storage_choice.hpp), "r16" or "float": float data's device format
  std::optional<double> brick_mb;  // largest brick image, MB (1e6 bytes); forces bricks when small
  std::optional<double> device_mb;  // device memory for resident bricks, MB; beyond it bricks stream
  // Host memory the volume may take, MB (host_budget_bytes(): default half the physical memory).
  // Files larger than it are mapped where they can be (unless --map-above says otherwise); on a CPU
  // device, whose device memory is host memory, the resident brick slots and the upload buffer
  // count against it beside what the volume holds in memory.
  std::optional<double> host_memory_mb;
  std::optional<double> step_voxels;
  // The pyramid level to render (scene/pyramid.hpp; 0, the default: full resolution): each level
  // halves every axis, the box staying the same. -1 (the viewer's preview): the finest level whose
  // voxels take at most `preview_mb`, when the volume's take more than four times that; else 0.
  int level = 0;
  double preview_mb = 64;
  // Front-to-back compositing stops at this accumulated opacity (render::FrameSettings; 1: never early).
  std::optional<double> termination_alpha;
  std::string integrator;  // "", "midpoint", "exact": how piecewise-linear channels integrate
  // Mode parameters: --param MODE.KEY=VALUE, and aliases set on every mode whose schema has the key.
  std::vector<std::string> params;
  std::string wavelength;  // length units, or "auto"
  std::string phase;  // rad, or "auto"
  std::optional<double> modulation, index_contrast;
  std::string shear;  // "AMOUNT[,ANGLE_DEG]", amount in voxels of the smallest spacing
  // Tools, in pixels of the output size (origin top left), overriding the scene's.
  std::vector<std::string> lenses;             // MODE:circle:CX,CY,R | MODE:rect:X,Y,W,H
  std::string slab;                            // CENTER,THICKNESS (length units)
  std::string slab_normal;                     // NX,NY,NZ
  std::vector<std::string> wavelength_points;  // X,Y,LAMBDA
  // Modes named in `modes` that the scene does not give parameters take the bundled default scene's
  // (the viewer's default set includes the multi-wavelength modes, which need control points).
  bool default_params = false;
  // --auto-contrast: the scene's png.auto_contrast at the 0.1st and 99.9th percentiles.
  bool auto_contrast = false;
  // Not an option: the processes of a split render (`mpirun -np N interfero render ...`,
  // core/collective.hpp), each rendering the bricks of its own slab of the volume along z; null: one
  // process.
  const Collective* processes = nullptr;
};

// Each mode's parameters in the bundled default scene (assets/scenes/default.json).
const nlohmann::ordered_json& default_mode_params();

struct Session final {
  Session() = default;
  Session(Session&&) = default;
  // Replacing a session tears the old one down as its destructor does (the renderer, which calls
  // into the modes' tables, before the registry that unloads them; the device last), and only
  // then takes the new one's members. A member-wise move would unload the modes first.
  Session& operator=(Session&& other) noexcept;
  ~Session() = default;

  app::Scene scene;
  // Shared with the renderer, which reads a streamed volume's bricks from it (no copy); replaced,
  // not edited, once the session has started.
  std::shared_ptr<scene::Volume> volume = std::make_shared<scene::Volume>();
  scene::VolumeStats stats;
  std::string volume_label;  // file path or "phantom cell 160"
  int level = 0;             // of the volume's pyramid (RenderOptions::level): 0, full resolution
  // A pyramid level renders the full resolution's specimen: its smallest spacing (the level's
  // reference length, render::FrameSettings), value statistics (the normalisation, the transfer
  // function's and index map's ranges) and medium. Unset at full resolution.
  struct FullResolution {
    double min_spacing = 0;
    scene::VolumeStats stats;
    app::MediumEstimate medium;
  };
  std::optional<FullResolution> full_resolution;
  std::vector<std::filesystem::path> inputs;  // files that must never be overwritten
  std::unique_ptr<gpu::Context> ctx;
  std::unique_ptr<plugin::ModeRegistry> registry;
  std::unique_ptr<render::Renderer> renderer;
  // Told as start_session uploads the volume (the viewer's progress bar); false cancels it.
  render::UploadProgress upload_progress;
  render::FrameSettings frame;
  scene::IndexMap index_map;
  // The medium's estimate (app/medium.hpp), made once when the session starts: the default index
  // map and the default transfer function both start at its level.
  app::MediumEstimate medium;
  std::vector<std::string> mode_instances;  // per rendered image: "<mode>", "<mode>@lens1", ...
  std::string context;                      // the mode under the lenses
  // What the orbit camera frames (camera.fit "occupied"): the full-frame modes' occupied extent,
  // found when the session starts; empty: the volume's box.
  std::optional<scene::OrbitFit> framed;
  // The angles (azimuth, elevation; degrees) `framed` was fitted from: the scene's camera.fit_at_deg,
  // or its own angles when it gives none.
  std::array<double, 2> framed_at_deg{0, 0};

  // Rebuilds the camera for an azimuth offset (bench turns the camera 1 degree a frame).
  void set_azimuth_offset(double degrees);

  // Float data's device format: "auto" (chosen from the scene, storage_choice.hpp), "r16", "float".
  std::string storage = "auto";
  render::BrickBudget budget;  // as last given to the renderer
  // Under "auto", chooses again from the scene as it is now (a mode edited to a sub-voxel shear needs
  // float) and uploads the volume again when the choice changed, logging what that cost.
  Status ensure_storage();
};

// --host-memory in bytes, or its default (half the physical memory); an input error outside
// [1 MB, 1e9 MB].
Result<uint64_t> host_budget_bytes(const RenderOptions& r);
// --channel: "" -> -1 (none), R/G/B -> 0/1/2, or an index from 0 to 63.
Result<int> parse_channel(const std::string& text);
Result<std::vector<double>> parse_numbers(const std::string& text, size_t n, const std::string& flag,
                                          const std::string& form);
// Writes --lens and --wavelength-point (pixels of the output size) into the scene, normalised.
Status apply_pixel_tools(const RenderOptions& r, app::Scene& sc, int width, int height, plugin::ModeRegistry& registry);
// Writes DIR/<stem>.png and .exr: the lenses over the context mode of the frame just rendered
// (`images`), composited on the device with each image's display range as `images` holds it (the
// auto-contrast) and read back; only the compositor's pass runs.
Status write_composite(Session& s, const std::vector<render::ModeImage>& images, const std::filesystem::path& dir,
                       const std::string& stem, bool exr = true);
// What `render` reads back of a frame: the full-frame images (written), and the lenses' too where
// the PNG auto-contrast takes their percentiles.
render::FrameOutputs written_outputs(const Session& s);
// Writes --index-contrast, --param and its aliases (--wavelength, --phase, --modulation, --shear)
// into the scene, each mode's by its schema.
Status apply_optics_overrides(const RenderOptions& r, app::Scene& sc, plugin::ModeRegistry& registry);
// The scene's index map on this volume's data range.
Result<scene::IndexMap> resolve_index_map(const app::IndexMapSpec& spec, const app::MediumEstimate& medium,
                                          const scene::VolumeStats& stats);
// The same map as the curve of (data value, f) points an editor starts from: the scene's points, or
// the linear map's two ends (f = 0 at the medium's level, or where resolve_index_map puts it).
std::vector<std::pair<double, double>> index_map_curve(const app::IndexMapSpec& spec,
                                                       const app::MediumEstimate& medium,
                                                       const scene::VolumeStats& stats);
Result<Session> open_session(const GlobalOptions& g, const RenderOptions& r);
// The same on a device the caller made (the viewer's, which presents to a window).
Result<Session> open_session(const GlobalOptions& g, const RenderOptions& r, std::unique_ptr<gpu::Context> ctx);
// open_session in two halves, so that the viewer can draw a progress bar while a large file loads:
// load_session touches no device (the scene, the command line's overrides, the volume read and
// checked; safe on another thread), start_session makes the device (unless `ctx` or s.ctx is
// given), loads the modes and uploads the volume.
Result<Session> load_session(const RenderOptions& r, io::ReadProgress* progress = nullptr);
Status start_session(Session& s, const GlobalOptions& g, const RenderOptions& r, std::unique_ptr<gpu::Context> ctx);
// The scene's modes and its lenses (each an instance of its mode in its region), checked against
// their schemas, as the renderer's modes (those it had are cleared first): what start_session does,
// and what an edit of the modes' parameters does again (the Python module).
Status add_scene_modes(Session& s);
// The scene's PNG auto-contrast (png.auto_contrast): each image's display range becomes the
// percentiles of the luminance (Rec. 709 weights on the linear values) over its region's rectangle.
// The EXR's values stay linear; the range chosen is logged and written to both files' metadata.
void apply_auto_contrast(const Session& s, std::vector<render::ModeImage>& images);
// Fails the run when the validation layer said anything (a validation message is a bug).
Status check_validation(const Session& s);
Result<std::array<int, 2>> parse_size(const std::string& s);
// DIR/<stem>.png and .exr; with `opd_map`, also DIR/<stem>-opd.png, a false-colour map of the
// mode's opd (or dopd) channel with its range in the PNG's text and the log.
Status write_mode_outputs(const Session& s, const render::ModeImage& img, const std::filesystem::path& dir,
                          const std::string& stem, bool opd_map = false);

}  // namespace interfero::app
