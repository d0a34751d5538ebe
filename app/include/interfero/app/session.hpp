#pragma once
// What every subcommand that renders shares: the scene with the command line's overrides applied
// (app/options.hpp), the volume, the device, the loaded modes and the renderer. Opened in two
// halves: load (load.cpp: no device) and start (start.cpp); what it writes is app/outputs.hpp's.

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
#include <interfero/app/options.hpp>
#include <interfero/app/scene_file.hpp>

namespace interfero::app {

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
// The scene's lenses alone, added after the modes the renderer has (the viewer's context, the
// benchmark's); a lens whose parameters its mode refuses is an error naming $.lenses[k].
Status add_lenses(Session& s);

}  // namespace interfero::app
