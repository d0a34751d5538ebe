#pragma once
// The viewer's model: the only code that edits the scene and the renderer. The panel, the mouse
// and the script all change the scene through it (edit), and compose() turns the scene as it is
// into the frame on the device: rendered at the window's size (reduced while the user drags), the
// lenses composited by the renderer's compositor pass, nothing of the modes' images read back.
#include <algorithm>
#include <array>
#include <chrono>
#include <filesystem>
#include <functional>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include <interfero/app/outputs.hpp>
#include <interfero/app/session.hpp>

namespace interfero::ui {

class ViewerModel {
 public:
  using Clock = std::chrono::steady_clock;
  ViewerModel(app::Session& s, std::string scene_file, std::string shader_dir)
      : s_(s), scene_file_(std::move(scene_file)), shader_dir_(std::move(shader_dir)) {}

  // How an edit reaches the renderer:
  //   View     the camera only: the next frame renders with it;
  //   Modes    the modes are built again; a failure (a parameter out of range) is shown and undone;
  //   Checked  the same, but a failure is returned and kept (a script's own change stops the script).
  enum class Edit { View, Modes, Checked };
  Status edit(const std::function<void(app::Scene&)>& change, Edit how);
  // The camera's intents, the mouse's and the script's: an orbit by degrees (which leaves an axis
  // view; the elevation held within ±89°), a pan by image heights, a zoom by a factor (0.05 to 200).
  void orbit(double azimuth_deg, double elevation_deg);
  void pan(double dx, double dy);
  void zoom(double factor);
  Status set_context(const std::string& mode);
  Status set_transfer_function(std::vector<scene::TfPoint> points);
  // `points`: (data value, f) as the scene file stores them.
  Status set_index_map(std::vector<std::pair<double, double>> points);
  // The index map in use as (data value, f) points (a linear map's two ends), for editing.
  std::vector<std::pair<double, double>> index_curve() const {
    return index_map_curve(s_.scene.index_map, s_.medium, s_.stats);
  }
  // A new lens, as "add a lens" makes it (not yet in the scene): a circle of radius 0.15 image
  // heights where it overlaps no lens (the image's centre first, then around it; the freest
  // place when the image is full), showing the scene's first mode that neither the context nor a
  // lens shows (the least shown one when every mode is).
  app::LensSpec new_lens() const;
  // A new wavelength control point at (u, v) (normalised) with the λ of the nearest point: the image
  // does not change until the new point gets its own λ.
  Status add_wavelength_point(double u, double v);

  // The session took a new scene (loaded behind the viewer's progress bar): start showing it.
  Status session_started();
  // The image's area in the window (window pixels: beside the panel): full frames are rendered at
  // its size, and the mouse's window coordinates are taken relative to it.
  void set_viewport(int x0, int y0, int width, int height);
  // A drag is under way (frames at a reduced size) or has ended; after 0.25 s without input the
  // next frame refines to full size.
  void set_interacting(bool on);
  void refine_when_idle();
  // After a dragged frame shown in `frame_ms` (render, compose, present): the next one's size.
  void adapt_drag_size(double frame_ms);
  void invalidate() { dirty_ = true; }
  // Every frame at full size, drags too (a recording stores what is shown: not the reduced frames).
  void set_full_quality(bool on) { full_quality_ = on; }
  // The window's images are B8G8R8A8 (render::FrameOutputs::display_bgra).
  void set_display_bgra(bool on) { display_bgra_ = on; }

  // Renders when something changed (or `force`); the frame stays on the device (shown()).
  Status compose(bool force = false);
  gpu::Image* shown() { return have_frame_ ? s_.renderer->composite_display() : nullptr; }
  // The full-size frame's files: the composite (PNG and EXR), as `render` writes them.
  Status screenshot(const std::filesystem::path& png);
  Status save_scene(const std::filesystem::path& file);
  // What the model has written since the last call, one line a file (the viewer's notices).
  std::vector<std::string> take_written() { return std::exchange(written_, {}); }

  // What the panel, the mouse and the script read.
  const app::Session& session() const { return s_; }
  app::Session& session_for_loading() { return s_; }
  const app::Scene& scene() const { return s_.scene; }
  const std::string& context() const { return s_.context; }
  const std::string& scene_file() const { return scene_file_; }
  void set_scene_file(std::string f) { scene_file_ = std::move(f); }
  std::string title() const;
  const nlohmann::json* context_params() const;
  const plugin::ModeSchema* schema_of(const std::string& mode) const;
  // The context mode's screen points (its schema's first screen_points parameter: the control
  // points of a multi-wavelength mode's λ, [x, y, λ] normalised), or null.
  const nlohmann::json* wavelength_points() const;
  // The context mode's parameters inside a scene being edited (the screen points created from the
  // schema's default when absent), for edit()'s changes.
  nlohmann::json* context_params_in(app::Scene& sc) const;
  nlohmann::json* wavelength_points_in(app::Scene& sc) const;
  // A window pixel in the image's normalised coordinates (0..1 across the image area).
  std::array<double, 2> to_image(double x, double y) const {
    return {(x - image_x0_) / std::max(1, image_w_), (y - image_y0_) / std::max(1, image_h_)};
  }
  // The lens under a window pixel (the last drawn wins), or -1.
  int lens_at(double x, double y) const;
  // The control point whose marker is within 10 pixels of a window pixel, or -1.
  int wavelength_point_at(double x, double y) const;
  const std::vector<uint64_t>& histogram() const { return histogram_; }
  // The last frame's scalars, per mode in the order the renderer holds them (0 the context mode,
  // then each lens): a scalar named like an automatic parameter is the value in use.
  // The display range each image was last shown with (0 the context, then each lens): what the
  // window shows and a screenshot writes.
  const std::vector<std::array<float, 2>>& shown_ranges() const { return shown_ranges_; }
  const std::map<std::string, double>* scalars_of(size_t mode) const {
    return mode < scalars_.size() ? &scalars_[mode] : nullptr;
  }
  bool dirty() const { return dirty_; }
  // Edits made so far (edit(), the transfer function, the index map): a script waits for them.
  int edits() const { return edits_; }
  bool interacting() const { return interacting_; }
  bool low_res_shown() const { return low_res_shown_; }
  int frame_width() const { return render_w_; }
  int frame_height() const { return render_h_; }
  double render_ms() const { return render_ms_; }
  int image_x0() const { return image_x0_; }
  int image_y0() const { return image_y0_; }
  int image_width() const { return image_w_; }
  int image_height() const { return image_h_; }
  const std::string& render_error() const { return render_error_; }
  const std::string& edit_error() const { return edit_error_; }
  bool has_frame() const { return have_frame_; }

 private:
  Status rebuild();
  const plugin::ParamSchema* screen_points_param() const;
  app::Session& s_;
  std::string scene_file_, shader_dir_;
  int image_w_ = 16, image_h_ = 16;  // the image area's size (window pixels)
  int image_x0_ = 0, image_y0_ = 0;
  std::vector<uint64_t> histogram_;
  std::vector<std::map<std::string, double>> scalars_;
  std::vector<std::array<float, 2>> shown_ranges_, mode_ranges_;  // of the normalised data value, behind both editors' curves
  bool have_frame_ = false;
  bool display_bgra_ = false;
  int render_w_ = 0, render_h_ = 0;
  double render_ms_ = 0;
  bool dirty_ = true;         // the scene changed: render again
  bool interacting_ = false;  // a drag is under way: render at a reduced size
  bool full_quality_ = false;
  bool low_res_shown_ = false;
  int drag_divisor_ = 2;
  int edits_ = 0;
  Clock::time_point last_input_ = Clock::now();
  std::string render_error_;  // the last frame's error (a shader that does not compile): shown, not fatal
  std::string edit_error_;    // why the last edit was refused: shown, not fatal
  std::vector<std::string> written_;  // take_written
  app::Scene good_scene_;   // the scene and context mode of the last rebuild that succeeded
  std::string good_context_;
};

}  // namespace interfero::ui
