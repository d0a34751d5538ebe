#include "viewer_model.hpp"

#include <interfero/core/atomic_file.hpp>
#include <interfero/io/image_io.hpp>
#include <interfero/render/composite.hpp>
#include <interfero/app/phase_check.hpp>

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>

namespace interfero::ui {

namespace fs = std::filesystem;

std::string ViewerModel::title() const {
  // What is shown: the volume by its file's name (or the phantom), the scene file when there is one,
  // and the mode under the lenses.
  const std::string volume = s_.scene.volume.file.empty() ? s_.volume_label
                                                          : fs::path(s_.scene.volume.file).filename().string();
  if (scene_file_.empty()) return fmt::format("Interfero - {} - {}", volume, s_.context);
  return fmt::format("Interfero - {} ({}) - {}", fs::path(scene_file_).filename().string(), volume, s_.context);
}

const nlohmann::json* ViewerModel::context_params() const {
  for (const auto& m : s_.scene.modes)
    if (m.name == s_.context) return &m.params;
  return nullptr;
}

nlohmann::json* ViewerModel::context_params_in(app::Scene& sc) const {
  for (auto& m : sc.modes)
    if (m.name == s_.context) return &m.params;
  return nullptr;
}

const plugin::ModeSchema* ViewerModel::schema_of(const std::string& mode) const {
  auto loaded = s_.registry->load(mode);
  return loaded ? &loaded.value()->schema() : nullptr;
}

// The context mode's schema parameter that holds its screen points (the first screen_points one),
// or null.
const plugin::ParamSchema* ViewerModel::screen_points_param() const {
  const plugin::ModeSchema* schema = schema_of(s_.context);
  if (!schema) return nullptr;
  for (const auto& q : schema->params())
    if (q.type == "screen_points") return &q;
  return nullptr;
}

nlohmann::json* ViewerModel::wavelength_points_in(app::Scene& sc) const {
  nlohmann::json* p = context_params_in(sc);
  const plugin::ParamSchema* q = screen_points_param();
  if (!p || !q) return nullptr;
  if (!p->contains(q->name) && q->default_value.is_array()) (*p)[q->name] = q->default_value;
  return (*p)[q->name].is_array() ? &(*p)[q->name] : nullptr;
}

const nlohmann::json* ViewerModel::wavelength_points() const {
  const nlohmann::json* p = context_params();
  const plugin::ParamSchema* q = screen_points_param();
  if (!p || !q) return nullptr;
  if (!p->contains(q->name)) return q->default_value.is_array() ? &q->default_value : nullptr;
  return (*p)[q->name].is_array() ? &(*p)[q->name] : nullptr;
}

int ViewerModel::lens_at(double x, double y) const {
  const auto [u, v] = to_image(x, y);
  for (int i = int(s_.scene.lenses.size()) - 1; i >= 0; --i) {
    const auto& l = s_.scene.lenses[size_t(i)];
    if (l.circle) {
      const double aspect = double(image_w_) / double(std::max(1, image_h_));
      const double dx = (u - l.cx) * aspect, dy = v - l.cy;
      if (dx * dx + dy * dy <= l.r * l.r) return i;
    } else if (u >= l.x && u <= l.x + l.w && v >= l.y && v <= l.y + l.h) {
      return i;
    }
  }
  return -1;
}

int ViewerModel::wavelength_point_at(double x, double y) const {
  const nlohmann::json* pts = wavelength_points();
  if (!pts) return -1;
  for (size_t i = 0; i < pts->size(); ++i) {
    const double px = image_x0_ + (*pts)[i][0].get<double>() * image_w_,
                 py = image_y0_ + (*pts)[i][1].get<double>() * image_h_;
    if (std::hypot(px - x, py - y) <= 10.0) return int(i);
  }
  return -1;
}

// The renderer holds the context mode and one instance per lens (lens regions depend on the image
// size through the circle's aspect, so they are rebuilt with it).
Status ViewerModel::rebuild() {
  // An edit that needs float texels (a sub-voxel shear) uploads the volume again first.
  IFO_TRY_STATUS(s_.ensure_storage());
  s_.renderer->clear_modes();
  const nlohmann::json* params = context_params();
  IFO_TRY(loaded, s_.registry->load(s_.context));
  IFO_TRY_STATUS(s_.renderer->add_mode(*loaded, params ? params->dump() : "{}"));
  IFO_TRY_STATUS(app::add_lenses(s_));
  if (s_.scene.slicer) {
    IFO_TRY(slab, scene::make_slab(*s_.scene.slicer, s_.volume->extent()));
    s_.frame.slab = slab;
  } else {
    s_.frame.slab.reset();
  }
  s_.set_azimuth_offset(0);
  dirty_ = true;
  good_scene_ = s_.scene;
  good_context_ = s_.context;
  return Ok{};
}

Status ViewerModel::edit(const std::function<void(app::Scene&)>& change, Edit how) {
  ++edits_;
  change(s_.scene);
  if (how == Edit::View) {
    s_.set_azimuth_offset(0);
    dirty_ = true;
    return Ok{};
  }
  Status st = rebuild();
  if (how == Edit::Checked || st.ok()) {
    if (st.ok()) edit_error_.clear();
    return st;
  }
  edit_error_ = st.error().message;
  spdlog::error("{} (the edit is undone)", edit_error_);
  s_.scene = good_scene_;
  s_.context = good_context_;
  if (Status again = rebuild(); !again.ok()) edit_error_ += "; the last good state fails too: " + again.error().message;
  return Ok{};
}

void ViewerModel::orbit(double azimuth_deg, double elevation_deg) {
  (void)edit(
      [&](app::Scene& sc) {
        sc.camera.view.clear();
        sc.camera.azimuth_deg += azimuth_deg;
        sc.camera.elevation_deg = std::clamp(sc.camera.elevation_deg + elevation_deg, -89.0, 89.0);
      },
      Edit::View);
}

void ViewerModel::pan(double dx, double dy) {
  (void)edit([&](app::Scene& sc) { sc.camera.pan = {sc.camera.pan[0] + dx, sc.camera.pan[1] + dy}; }, Edit::View);
}

void ViewerModel::zoom(double factor) {
  (void)edit([&](app::Scene& sc) { sc.camera.zoom = std::clamp(sc.camera.zoom * factor, 0.05, 200.0); }, Edit::View);
}

Status ViewerModel::set_context(const std::string& mode) {
  if (std::none_of(s_.scene.modes.begin(), s_.scene.modes.end(), [&](const auto& x) { return x.name == mode; }))
    return input_error(fmt::format("the scene has no mode '{}'", mode));
  // (the scene's own too: what a screenshot's metadata and a saved scene name)
  const std::string before = s_.context;
  s_.context = s_.scene.context = mode;
  Status st = rebuild();
  if (!st) {
    s_.context = s_.scene.context = before;
    if (Status again = rebuild(); !again.ok()) spdlog::error("{}", again.error().message);
  }
  return st;
}

Status ViewerModel::set_transfer_function(std::vector<scene::TfPoint> points) {
  IFO_TRY(tf, scene::TransferFunction::create(std::move(points)));
  ++edits_;
  s_.scene.transfer_function = tf;
  s_.renderer->set_transfer_function(tf);
  dirty_ = true;
  return Ok{};
}

Status ViewerModel::set_index_map(std::vector<std::pair<double, double>> points) {
  app::IndexMapSpec spec;
  spec.points = std::move(points);
  IFO_TRY(m, app::resolve_index_map(spec, s_.medium, s_.stats));
  ++edits_;
  s_.scene.index_map = spec;
  s_.index_map = m;
  s_.renderer->set_index_map(m);
  dirty_ = true;
  return Ok{};
}

app::LensSpec ViewerModel::new_lens() const {
  app::LensSpec l;
  l.r = 0.15;
  // The mode: the least shown one, the scene's order breaking ties (the context counts as shown).
  std::map<std::string, int> shown;
  for (const auto& m : s_.scene.modes) shown[m.name] = m.name == s_.context ? 1 : 0;
  for (const auto& other : s_.scene.lenses) ++shown[other.mode];
  int fewest = 1 << 30;
  for (const auto& m : s_.scene.modes)
    if (shown[m.name] < fewest) fewest = shown[m.name], l.mode = m.name, l.params = m.params;
  // The place, in image heights (x scaled by the aspect, as a circle's radius is): candidates from
  // the centre outwards on a grid of half a lens, the first that clears every lens by 0.02 and stays inside
  // the image, else the one farthest from every lens.
  const double aspect = double(image_w_) / double(std::max(1, image_h_));
  const auto clearance = [&](double cx, double cy) {
    double c = 1e300;
    for (const auto& o : s_.scene.lenses) {
      const double ox = o.circle ? o.cx : o.x + 0.5 * o.w, oy = o.circle ? o.cy : o.y + 0.5 * o.h;
      const double orad = o.circle ? o.r : 0.5 * std::hypot(o.w * aspect, o.h);
      c = std::min(c, std::hypot((cx - ox) * aspect, cy - oy) - orad - l.r);
    }
    return c;
  };
  std::vector<std::array<double, 2>> candidates;
  const double step = 0.5 * l.r;
  for (int j = -int(0.5 / step); j <= int(0.5 / step); ++j)
    for (int i = -int(0.5 * aspect / step); i <= int(0.5 * aspect / step); ++i) {
      const double cx = 0.5 + i * step / aspect, cy = 0.5 + j * step;
      if ((cx - 0.5) * aspect + 0.5 * aspect < l.r || (0.5 - cx) * aspect + 0.5 * aspect < l.r || cy < l.r || cy > 1 - l.r)
        continue;
      candidates.push_back({cx, cy});
    }
  std::stable_sort(candidates.begin(), candidates.end(), [&](const auto& a, const auto& b) {
    return std::hypot((a[0] - 0.5) * aspect, a[1] - 0.5) < std::hypot((b[0] - 0.5) * aspect, b[1] - 0.5);
  });
  double best = -1e300;
  for (const auto& [cx, cy] : candidates) {
    const double c = clearance(cx, cy);
    if (c >= 0.02) {  // (a gap the outlines do not close)
      l.cx = cx, l.cy = cy;
      return l;
    }
    if (c > best) best = c, l.cx = cx, l.cy = cy;
  }
  return l;
}

Status ViewerModel::add_wavelength_point(double u, double v) {
  if (!wavelength_points()) return input_error(fmt::format("the mode {} has no wavelength control points", s_.context));
  if (wavelength_points()->size() >= 32) return input_error("at most 32 wavelength control points");
  double lambda = 1.0, best = 1e300;
  for (const auto& q : *wavelength_points()) {
    const double d = std::hypot(q[0].get<double>() - u, q[1].get<double>() - v);
    if (d < best) best = d, lambda = q[2].get<double>();
  }
  IFO_TRY_STATUS(edit(
      [&](app::Scene& sc) {
        wavelength_points_in(sc)->push_back({std::clamp(u, 0.0, 1.0), std::clamp(v, 0.0, 1.0), lambda});
      },
      Edit::Checked));
  spdlog::info("wavelength control point {} at ({:.3f}, {:.3f}), lambda {}", wavelength_points()->size(), u, v, lambda);
  return Ok{};
}

Status ViewerModel::session_started() {
  if (!shader_dir_.empty()) s_.renderer->set_shader_override_dir(shader_dir_);
  histogram_ = scene::value_histogram(*s_.volume, s_.stats, 128);
  have_frame_ = false;
  dirty_ = true;
  return rebuild();
}

void ViewerModel::set_viewport(int x0, int y0, int width, int height) {
  width = std::max(16, width);
  height = std::max(16, height);
  if (width != image_w_ || height != image_h_) dirty_ = true;
  image_w_ = width;
  image_h_ = height;
  image_x0_ = x0;
  image_y0_ = y0;
}

void ViewerModel::set_interacting(bool on) {
  interacting_ = on;
  if (on) last_input_ = Clock::now();
  dirty_ = true;
}

void ViewerModel::refine_when_idle() {
  if (interacting_ && Clock::now() - last_input_ > std::chrono::milliseconds(250)) {
    interacting_ = false;
    dirty_ = true;
  }
  if (!interacting_ && low_res_shown_) dirty_ = true;
}

void ViewerModel::adapt_drag_size(double frame_ms) {
  if (!low_res_shown_) return;
  if (frame_ms > 95 && drag_divisor_ < 4) ++drag_divisor_;
  if (frame_ms < 50 && drag_divisor_ > 2) --drag_divisor_;
}

Status ViewerModel::compose(bool force) {
  if (!dirty_ && !force && have_frame_) return Ok{};
  // A reduced size while the user drags, full once idle: half a side to start, a third or a quarter
  // when dragged frames take more than 95 ms on screen (10 frames/s), see adapt_drag_size.
  const bool low = interacting_ && !full_quality_;
  const int div = low ? drag_divisor_ : 1;
  const int w = std::max(16, image_w_ / div), h = std::max(16, image_h_ / div);
  if (w != s_.frame.width || h != s_.frame.height) {
    s_.frame.width = w;
    s_.frame.height = h;
    IFO_TRY_STATUS(rebuild());
  }
  const auto t0 = Clock::now();
  // The lenses are composited on the device and presented from there: nothing of the modes' images
  // is read back while the window is open (a screenshot reads what it writes).
  render::FrameOutputs out;
  out.images = render::FrameOutputs::Images::None;
  out.composite = true;
  out.context = 0;  // (the context mode is added first, rebuild)
  out.display_bgra = display_bgra_;
  // The contrast (the scene's "display"): the percentiles found on the device from the frame, the
  // modes' own ranges, or the user's window over the context (the lenses keep their modes').
  const size_t n_images = 1 + s_.scene.lenses.size();
  const auto contrast = s_.scene.display_contrast;
  if (contrast == app::Scene::Contrast::Auto) out.auto_display_range = std::array<float, 2>{0.1f, 99.9f};
  if (contrast == app::Scene::Contrast::Window && mode_ranges_.size() == n_images) {
    out.display_ranges = mode_ranges_;
    out.display_ranges[0] = {float(s_.scene.display_window[0]), float(s_.scene.display_window[1])};
  }
  auto frame = s_.renderer->render(s_.frame, out);
  if (frame && contrast == app::Scene::Contrast::Window && out.display_ranges.empty()) {
    // (the lenses' own ranges were not known yet: once more with them, only the compositor runs)
    mode_ranges_.clear();
    for (const auto& img : frame->images) mode_ranges_.push_back({img.display_lo, img.display_hi});
    out.display_ranges = mode_ranges_;
    out.display_ranges[0] = {float(s_.scene.display_window[0]), float(s_.scene.display_window[1])};
    frame = s_.renderer->render(s_.frame, out);
  }
  if (!frame) {
    // With hot reload, an edit that does not compile keeps the last good image and says why.
    if (shader_dir_.empty() || !have_frame_) return frame.error();
    if (render_error_ != frame.error().message) spdlog::error("{}", frame.error().message);
    render_error_ = frame.error().message;
    dirty_ = false;
    return Ok{};
  }
  render_error_.clear();
  scalars_.clear();
  mode_ranges_.clear();
  for (const auto& img : frame->images) {
    scalars_.push_back(img.scalars);
    mode_ranges_.push_back({img.display_lo, img.display_hi});
  }
  shown_ranges_ = contrast == app::Scene::Contrast::Auto     ? frame->display_ranges
                  : contrast == app::Scene::Contrast::Window ? out.display_ranges
                                                               : mode_ranges_;
  render_ms_ = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
  spdlog::debug("frame {}x{}{} in {:.1f} ms", w, h, low ? " (reduced: a drag)" : "", render_ms_);
  render_w_ = w;
  render_h_ = h;
  low_res_shown_ = low;
  have_frame_ = true;
  dirty_ = false;
  return Ok{};
}

Status ViewerModel::screenshot(const fs::path& png) {
  // The composed frame at full size (a drag's reduced frame is refined first).
  if (low_res_shown_ || dirty_) {
    interacting_ = false;
    IFO_TRY_STATUS(compose(true));
  }
  // The same files as `render`'s composite: the lenses over the context mode, PNG and EXR. The
  // frame is on the device: rendering it again with its images read back runs no pass.
  IFO_TRY(rendered, s_.renderer->render(s_.frame));
  std::vector<render::ModeImage> frame = std::move(rendered);
  for (const auto& img : frame) app::warn_if_phase_lost(img);
  // (with the ranges the window shows them with: the PNG is what the window shows)
  if (shown_ranges_.size() == frame.size())
    for (size_t i = 0; i < frame.size(); ++i) {
      frame[i].display_lo = shown_ranges_[i][0];
      frame[i].display_hi = shown_ranges_[i][1];
    }
  fs::path exr = png;
  exr.replace_extension(".exr");
  IFO_TRY_STATUS(app::write_composite(s_, frame, png.has_parent_path() ? png.parent_path() : fs::path("."),
                                 png.stem().string()));
  // The files' compositor pass wrote the display image in R, G, B, A order with the files' display
  // ranges; the window presents that image as it is, so the window's own composite is made again
  // (only the compositor's pass runs) or a B8G8R8A8 window shows red and blue swapped.
  IFO_TRY_STATUS(compose(true));
  spdlog::info("screenshot: {} and {}", png.string(), exr.string());
  written_.push_back(fmt::format("screenshot {} (and .exr)", png.string()));
  return Ok{};
}

Status ViewerModel::save_scene(const fs::path& file) {
  for (const auto& in : s_.inputs)
    if (io::same_file(in, file) && file.extension() != ".json")
      return input_error(fmt::format("{}: is an input of this session, not a scene file", file.string()));
  std::error_code ec;
  if (file.has_parent_path()) fs::create_directories(file.parent_path(), ec);
  // A scene file names its volume relative to its own folder (load_scene resolves it so): the path
  // held here is relative to the working folder, so it is rewritten for where the file goes.
  // What reproduces the picture shown: the mode under the lenses, and the angles the orbit was
  // framed from when the camera has turned since (a load frames at them, not at the new angles).
  app::Scene out = s_.scene;
  out.context = s_.context;
  out.camera.fit_at_deg.reset();
  if (s_.framed && out.camera.view.empty() &&
      s_.framed_at_deg != std::array<double, 2>{out.camera.azimuth_deg, out.camera.elevation_deg})
    out.camera.fit_at_deg = s_.framed_at_deg;
  if (!out.volume.file.empty()) {
    const fs::path volume = fs::absolute(out.volume.file, ec), base = fs::absolute(file, ec).parent_path();
    if (!ec) out.volume.file = volume.lexically_proximate(base).string();
  }
  IFO_TRY_STATUS(write_file_atomically(file, app::scene_to_json(out).dump(2) + "\n"));
  spdlog::info("saved the scene to {}", file.string());
  written_.push_back(fmt::format("saved to {}", file.string()));
  return Ok{};
}

}  // namespace interfero::ui
