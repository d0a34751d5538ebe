#include <interfero/ui/viewer.hpp>

#include "curve_editor.hpp"
#include "presenter.hpp"
#include "slicer_view.hpp"
#include <interfero/ui/assets.hpp>
#include <interfero/ui/phase_check.hpp>

#define GLFW_INCLUDE_VULKAN
#include <GLFW/glfw3.h>
#include <backends/imgui_impl_glfw.h>
#include <backends/imgui_impl_vulkan.h>
#include <imgui.h>

#include <interfero/gpu/vk_check.hpp>
#include <interfero/io/image_io.hpp>
#include <interfero/render/composite.hpp>

#include <nlohmann/json.hpp>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>
#include <future>
#include <set>
#include <sstream>
#include <thread>

#include <malloc.h>
#include <unistd.h>

namespace interfero::ui {

namespace {

// The process's resident set (/proc/self/statm), KiB; 0 where it cannot be read.
uint64_t resident_kib() {
  std::ifstream f("/proc/self/statm");
  uint64_t size = 0, resident = 0;
  if (!(f >> size >> resident)) return 0;
  return resident * uint64_t(sysconf(_SC_PAGESIZE)) / 1024;
}

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;


// Writes `text` to `file` so that a crash mid-save leaves the old file whole: a sibling temporary,
// flushed, then renamed over it (rename is atomic on one file system).
Status save_atomically(const fs::path& file, const std::string& text) {
  const fs::path part = file.string() + ".part";
  {
    std::ofstream f(part, std::ios::binary | std::ios::trunc);
    f << text;
    f.flush();
    if (!f) return input_error(fmt::format("{}: cannot be written", part.string()));
  }
  std::error_code ec;
  fs::rename(part, file, ec);
  if (ec) return input_error(fmt::format("{}: cannot replace it ({})", file.string(), ec.message()));
  return Ok{};
}

class Viewer {
 public:
  Viewer(GLFWwindow* w, Session& s, const ViewOptions& o, std::string scene_file)
      : window_(w), s_(s), opt_(o), scene_file_(std::move(scene_file)) {}
  ~Viewer();
  // The window's swapchain and Dear ImGui: everything that needs the device but not the scene.
  Status init_display();
  // Reads the scene's volume on a worker thread while this one draws a progress bar, then starts
  // the session on the viewer's device.
  Status load(const GlobalOptions& g, const RenderOptions& r);
  Status run();
  bool loaded() const { return loaded_; }
  // Replaces the session with another scene file's (its volume, modes, lenses); the old one stays
  // when the file cannot be loaded.
  Status load_scene_file(const fs::path& file);

  // Mouse input from GLFW (the callbacks forward here).
  void on_mouse_button(int button, int action, int mods);
  void on_cursor(double x, double y);
  // Where the pointer was as of the last event handled. (glfwGetCursorPos asks the X server where
  // it is now: a press handled after the moves that followed it, as in a slow frame, would start
  // its drag at the drag's end and move nothing.)
  void pointer(double& x, double& y) const;
  void on_scroll(double dy);

 private:
  GLFWwindow* window_;
  Session& s_;
  ViewOptions opt_;
  std::string scene_file_;
  std::unique_ptr<Presenter> presenter_;  // the swapchain and Dear ImGui (presenter.hpp)
  VkExtent2D extent_{};                   // the window's size as the presenter last followed it
  bool loaded_ = false;  // the session is complete (input before that is ignored)
  GlobalOptions g_;      // what the session was opened with (a scene loaded later reuses them)
  RenderOptions r_;
  std::array<char, 1024> scene_path_{};  // the panel's scene file field
  std::string scene_io_message_;
  std::string grab_file_;  // the next present also writes the window's image here (PNG)

  // What is shown.
  std::vector<render::ModeImage> images_out_;  // the last frame's metadata and scalars (no pixels)
  int render_w_ = 0, render_h_ = 0;
  double render_ms_ = 0;
  bool dirty_ = true;         // the scene changed: render again
  bool interacting_ = false;  // a drag is under way: render at half resolution
  Clock::time_point last_input_ = Clock::now();
  bool low_res_shown_ = false;
  int drag_divisor_ = 2;

  // Mouse state: a left drag orbits (or moves the lens or λ point under it), a right or middle drag
  // (or Shift with the left) pans.
  bool dragging_ = false;
  bool panning_ = false;
  int drag_lens_ = -1;
  int drag_point_ = -1;  // a multi-wavelength control point
  double mx_ = 0, my_ = 0;
  bool have_cursor_ = false;
  double cursor_x_ = 0, cursor_y_ = 0;  // the last cursor event's position
  int real_drags_ = 0;   // drags by the window system (a script can wait for one)
  int real_inputs_ = 0;  // drags and placed λ points by the window system (`wait-input N`)
  int wait_inputs_ = 0;

  bool show_help_ = false, show_panel_ = true, dock_left_ = false;
  // The editors.
  std::vector<uint64_t> histogram_;  // of the normalised data value, behind both curves
  CurveEditor tf_editor_, index_editor_;
  SlicerView slicer_view_;
  std::set<std::string> open_sections_;  // panel sections a script opened
  double index_range_ = 0;  // the index editor's vertical range (f), fixed while the user drags
  std::string render_error_;  // the last frame's error (a shader that does not compile): shown, not fatal
  std::string edit_error_;    // why the last edit was refused (a parameter out of range): shown, not fatal
  scene::Scene good_scene_;   // the scene and context mode of the last rebuild that succeeded
  std::string good_context_;
  Clock::time_point last_shader_poll_ = Clock::now();
  int frame_ = 0;
  std::vector<std::string> script_;
  size_t script_pos_ = 0;
  int wait_frames_ = 0;
  Clock::time_point wait_drag_since_{};
  bool waiting_drag_ = false;
  bool quit_ = false;
  int screenshots_ = 0;

  Status follow_window();
  Status rebuild_modes();
  // An edit from the panel or the mouse: rebuilds the modes; a failure is shown in the panel and
  // the scene goes back to the last state whose modes built.
  void apply_edit();
  Status render_scene();
  Status present();
  Status show_progress(const std::string& text, float fraction);
  Status init_scene();
  void draw_ui();
  bool section(const char* name);
  Status run_script_line(const std::string& line);
  Status screenshot(const fs::path& png);
  Status save_scene(const fs::path& file);
  std::string title() const;
  int lens_at(double x, double y) const;
  // Multi-wavelength control points of the context mode ([x, y, λ], normalised), or null.
  nlohmann::json* wavelength_points();
  const plugin::ModeSchema* schema_of(const std::string& mode);
  int wavelength_point_at(double x, double y);
  Status add_wavelength_point(double u, double v);
  void edit_transfer_function();
  void edit_index_map();
  void edit_wavelength_points();
  void draw_wavelength_markers();
  Status apply_transfer_function(std::vector<scene::TfPoint> points);
  Status apply_index_map(std::vector<std::pair<double, double>> points);
  double panel_x() const { return dock_left_ ? 0.0 : double(extent_.width) - kPanelWidth; }
  // After a dragged frame shown in `frame_ms` (render, compose, present): the next one's size.
  void adapt_drag_size(double frame_ms) {
    if (!low_res_shown_) return;
    if (frame_ms > 95 && drag_divisor_ < 4) ++drag_divisor_;
    if (frame_ms < 50 && drag_divisor_ > 2) --drag_divisor_;
  }
  bool over_ui(double x, double y) const;
  static constexpr double kPanelWidth = 330;
  nlohmann::json* context_params();
};

Viewer::~Viewer() = default;

std::string Viewer::title() const {
  return fmt::format("Interfero - {} - {}", scene_file_.empty() ? "default cell specimen" : scene_file_, s_.context);
}

nlohmann::json* Viewer::context_params() {
  for (auto& m : s_.scene.modes)
    if (m.name == s_.context) return &m.params;
  return nullptr;
}

Status Viewer::init_display() {
  IFO_TRY(p, Presenter::create(window_, *s_.ctx));
  presenter_ = std::move(p);
  extent_ = presenter_->extent();
  if (!opt_.script.empty()) {
    std::ifstream f(opt_.script);
    if (!f) return input_error(fmt::format("{}: the script cannot be read", opt_.script));
    std::string line;
    while (std::getline(f, line)) {
      const auto h = line.find('#');
      if (h != std::string::npos) line.resize(h);
      if (line.find_first_not_of(" \t\r") != std::string::npos) script_.push_back(line);
    }
  }
  return Ok{};
}

Status Viewer::show_progress(const std::string& text, float fraction) {
  presenter_->begin_ui();
  const float w = std::min(520.0f, float(extent_.width) - 20.0f);
  ImGui::SetNextWindowPos(ImVec2(0.5f * (float(extent_.width) - w), 0.5f * float(extent_.height) - 40.0f), ImGuiCond_Always);
  ImGui::SetNextWindowSize(ImVec2(w, 0.0f), ImGuiCond_Always);
  ImGui::Begin("Loading", nullptr, ImGuiWindowFlags_NoMove | ImGuiWindowFlags_NoResize | ImGuiWindowFlags_NoCollapse);
  ImGui::TextWrapped("%s", text.c_str());
  if (fraction >= 0) ImGui::ProgressBar(fraction, ImVec2(-1.0f, 0.0f));
  ImGui::End();
  ImGui::Render();
  IFO_TRY(remade, presenter_->present(nullptr));
  if (remade) extent_ = presenter_->extent();
  return Ok{};
}

Status Viewer::load(const GlobalOptions& g, const RenderOptions& r) {
  glfwSetWindowTitle(window_, "Interfero - loading");
  io::ReadProgress progress;
  const auto t0 = Clock::now();
  // The worker touches no device: the queue stays this thread's (presenting the progress frames).
  auto worker = std::async(std::launch::async, [&r, &progress] { return load_session(r, &progress); });
  const std::string what = r.volume_file.empty() ? (r.scene_file.empty() ? "the default specimen" : r.scene_file)
                                                 : r.volume_file;
  int frames = 0;
  do {
    glfwPollEvents();
    const uint64_t done = progress.done, total = progress.total;
    const double secs = std::chrono::duration<double>(Clock::now() - t0).count();
    const std::string text =
        total > 0 ? fmt::format("Loading {}: {:.0f} of {:.0f} MB read ({:.1f} s)", what, done / 1e6, total / 1e6, secs)
                  : fmt::format("Loading {} ({:.1f} s)", what, secs);
    IFO_TRY_STATUS(show_progress(text, total > 0 ? float(double(done) / double(total)) : -1.0f));
    ++frames;
  } while (worker.wait_for(std::chrono::milliseconds(50)) != std::future_status::ready);
  IFO_TRY(session, worker.get());
  const double read_s = std::chrono::duration<double>(Clock::now() - t0).count();
  vkDeviceWaitIdle(s_.ctx->device());  // (a scene loaded in the viewer replaces a session whose work is done)
  render_w_ = 0;  // (no frame of the old session is shown while the new one uploads)
  session.ctx = std::move(s_.ctx);
  s_ = std::move(session);
  g_ = g;
  r_ = r;
  IFO_TRY_STATUS(show_progress(fmt::format("Uploading {} to the device", s_.volume_label), -1.0f));
  IFO_TRY_STATUS(start_session(s_, g, r, nullptr));
  if (!opt_.shader_dir.empty()) s_.renderer->set_shader_override_dir(opt_.shader_dir);
  spdlog::info("loaded {} in {:.2f} s (read and checked in {:.2f} s, {:.1f} MB; {} progress frames shown)", s_.volume_label,
               std::chrono::duration<double>(Clock::now() - t0).count(), read_s, double(progress.done) / 1e6, frames + 1);
  return init_scene();
}

Status Viewer::load_scene_file(const fs::path& file) {
  std::error_code ec;
  if (!fs::is_regular_file(file, ec)) return input_error(fmt::format("{}: no such scene file", file.string()));
  RenderOptions r = r_;
  r.scene_file = file.string();
  r.volume_file.clear();
  r.modes.clear();
  // (the window's size, as at the start)
  r.size = fmt::format("{}x{}", std::max(16u, extent_.width), std::max(16u, extent_.height));
  IFO_TRY_STATUS(load(g_, r));
  scene_file_ = file.string();
  glfwSetWindowTitle(window_, title().c_str());
  spdlog::info("loaded the scene {}", file.string());
  return Ok{};
}

Status Viewer::init_scene() {
  glfwSetWindowTitle(window_, title().c_str());
  histogram_ = scene::value_histogram(s_.volume, s_.stats, 128);
  images_out_.clear();
  dirty_ = true;
  loaded_ = true;
  return rebuild_modes();
}

Status Viewer::follow_window() {
  IFO_TRY(changed, presenter_->follow_window());
  extent_ = presenter_->extent();
  if (changed) dirty_ = true;
  return Ok{};
}

// The renderer holds the context mode and one instance per lens (lens regions depend on the image
// size through the circle's aspect, so they are rebuilt with it).
Status Viewer::rebuild_modes() {
  // An edit that needs float texels (a sub-voxel shear) uploads the volume again first.
  IFO_TRY_STATUS(s_.ensure_storage());
  s_.renderer->clear_modes();
  const nlohmann::json* params = context_params();
  IFO_TRY(loaded, s_.registry->load(s_.context));
  IFO_TRY_STATUS(s_.renderer->add_mode(*loaded, params ? params->dump() : "{}"));
  for (const auto& l : s_.scene.lenses) {
    IFO_TRY(lm, s_.registry->load(l.mode));
    const IfoRegion region = l.circle ? render::circle_region(l.cx, l.cy, l.r, l.feather, s_.frame.width, s_.frame.height)
                                      : render::rect_region(l.x, l.y, l.w, l.h, l.feather);
    IFO_TRY_STATUS(s_.renderer->add_mode(*lm, l.params.dump(), region));
  }
  if (s_.scene.slicer) {
    IFO_TRY(slab, scene::make_slab(*s_.scene.slicer, s_.volume.extent()));
    s_.frame.slab = slab;
  } else {
    s_.frame.slab.reset();
  }
  s_.set_azimuth_offset(0);
  glfwSetWindowTitle(window_, title().c_str());
  dirty_ = true;
  good_scene_ = s_.scene;
  good_context_ = s_.context;
  return Ok{};
}

void Viewer::apply_edit() {
  Status st = rebuild_modes();
  if (st.ok()) {
    edit_error_.clear();
    return;
  }
  edit_error_ = st.error().message;
  spdlog::error("{} (the edit is undone)", edit_error_);
  s_.scene = good_scene_;
  s_.context = good_context_;
  if (Status again = rebuild_modes(); !again.ok()) edit_error_ += "; the last good state fails too: " + again.error().message;
}

Status Viewer::render_scene() {
  // A reduced size while the user drags, full once idle: half a side to start, a third or a quarter
  // when dragged frames take more than 95 ms on screen (10 frames/s), see adapt_drag_size.
  const bool low = interacting_;
  const int div = low ? drag_divisor_ : 1;
  const int w = std::max(16, int(extent_.width) / div), h = std::max(16, int(extent_.height) / div);
  if (w != s_.frame.width || h != s_.frame.height) {
    s_.frame.width = w;
    s_.frame.height = h;
    IFO_TRY_STATUS(rebuild_modes());
  }
  const auto t0 = Clock::now();
  // The lenses are composited on the device and presented from there: nothing of the modes' images
  // is read back while the window is open (a screenshot reads what it writes).
  render::FrameOutputs out;
  out.images = render::FrameOutputs::Images::None;
  out.composite = true;
  out.context = 0;  // (the context mode is added first, rebuild_modes)
  out.display_bgra = presenter_->wants_bgra();
  auto images = s_.renderer->render(s_.frame, out);
  if (!images) {
    // With hot reload, an edit that does not compile keeps the last good image and says why.
    if (opt_.shader_dir.empty() || images_out_.empty()) return images.error();
    if (render_error_ != images.error().message) spdlog::error("{}", images.error().message);
    render_error_ = images.error().message;
    dirty_ = false;
    return Ok{};
  }
  render_error_.clear();
  images_out_ = std::move(images).value().images;  // (metadata and scalars: no pixels come back)
  render_ms_ = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
  render_w_ = w;
  render_h_ = h;
  low_res_shown_ = low;
  dirty_ = false;
  return Ok{};
}

Status Viewer::present() {
  gpu::Image* shown = render_w_ > 0 ? s_.renderer->composite_display() : nullptr;
  io::PngImage grabbed;
  IFO_TRY(remade, presenter_->present(shown, grab_file_.empty() ? nullptr : &grabbed));
  extent_ = presenter_->extent();
  if (remade) dirty_ = true;
  if (!grab_file_.empty()) {
    const fs::path file = grab_file_;
    grab_file_.clear();
    for (const auto& in : s_.inputs)
      if (io::same_file(in, file)) return input_error(fmt::format("{}: is an input of this session", file.string()));
    IFO_TRY_STATUS(io::write_png_rgba8(file, grabbed));
    spdlog::info("window grabbed: {}", file.string());
  }
  return Ok{};
}

int Viewer::lens_at(double x, double y) const {
  const double u = x / std::max(1u, extent_.width), v = y / std::max(1u, extent_.height);
  for (int i = int(s_.scene.lenses.size()) - 1; i >= 0; --i) {
    const auto& l = s_.scene.lenses[size_t(i)];
    if (l.circle) {
      const double aspect = double(extent_.width) / double(std::max(1u, extent_.height));
      const double dx = (u - l.cx) * aspect, dy = v - l.cy;
      if (dx * dx + dy * dy <= l.r * l.r) return i;
    } else if (u >= l.x && u <= l.x + l.w && v >= l.y && v <= l.y + l.h) {
      return i;
    }
  }
  return -1;
}

// Whether the pointer is on the panel now. (ImGui's WantCaptureMouse describes the last frame: a
// press right after the pointer arrived from the panel would be lost.)
bool Viewer::over_ui(double x, double) const {
  return (show_panel_ && x >= panel_x() && x < panel_x() + kPanelWidth) || show_help_ || ImGui::IsAnyItemActive();
}

void Viewer::on_mouse_button(int button, int action, int mods) {
  if (!loaded_) return;
  if (button != GLFW_MOUSE_BUTTON_LEFT && button != GLFW_MOUSE_BUTTON_RIGHT && button != GLFW_MOUSE_BUTTON_MIDDLE) return;
  if (action == GLFW_PRESS) {
    pointer(mx_, my_);
    spdlog::debug("mouse press {} at {:.0f},{:.0f}", button, mx_, my_);
    if (over_ui(mx_, my_) || dragging_) return;
    const double u = mx_ / std::max(1u, extent_.width), v = my_ / std::max(1u, extent_.height);
    // Ctrl+click on a multi-wavelength image places a control point there.
    if (button == GLFW_MOUSE_BUTTON_LEFT && (mods & GLFW_MOD_CONTROL) && wavelength_points()) {
      const Status st = add_wavelength_point(u, v);
      if (!st) spdlog::error("{}", st.error().message);
      ++real_inputs_;
      return;
    }
    dragging_ = true;
    panning_ = button != GLFW_MOUSE_BUTTON_LEFT || (mods & GLFW_MOD_SHIFT);
    drag_point_ = panning_ ? -1 : wavelength_point_at(mx_, my_);
    drag_lens_ = panning_ || drag_point_ >= 0 ? -1 : lens_at(mx_, my_);
  } else if (action == GLFW_RELEASE && dragging_) {
    dragging_ = false;
    panning_ = false;
    drag_point_ = -1;
    ++real_drags_;
    ++real_inputs_;
  }
}

void Viewer::pointer(double& x, double& y) const {
  if (have_cursor_) {
    x = cursor_x_;
    y = cursor_y_;
  } else {
    glfwGetCursorPos(window_, &x, &y);
  }
}

void Viewer::on_cursor(double x, double y) {
  have_cursor_ = true;
  cursor_x_ = x;
  cursor_y_ = y;
  if (!dragging_ || !loaded_) return;
  const double dx = x - mx_, dy = y - my_;
  mx_ = x;
  my_ = y;
  if (dx == 0 && dy == 0) return;
  interacting_ = true;
  last_input_ = Clock::now();
  if (panning_) {
    // The specimen follows the mouse: pan is in image heights, the image fills the window.
    auto& c = s_.scene.camera;
    const double hpx = std::max(1u, extent_.height);
    c.pan = {c.pan[0] + dx / hpx, c.pan[1] + dy / hpx};
    s_.set_azimuth_offset(0);
    dirty_ = true;
    return;
  }
  if (drag_point_ >= 0) {
    nlohmann::json* pts = wavelength_points();
    if (!pts || drag_point_ >= int(pts->size())) return;
    auto& q = (*pts)[size_t(drag_point_)];
    q[0] = std::clamp(q[0].get<double>() + dx / std::max(1u, extent_.width), 0.0, 1.0);
    q[1] = std::clamp(q[1].get<double>() + dy / std::max(1u, extent_.height), 0.0, 1.0);
    apply_edit();  // only the interference pass runs again: the rays are cached
    return;
  }
  if (drag_lens_ >= 0) {
    // Dragging a lens moves it (normalised coordinates, so it keeps its place on a resize).
    auto& l = s_.scene.lenses[size_t(drag_lens_)];
    const double du = dx / std::max(1u, extent_.width), dv = dy / std::max(1u, extent_.height);
    if (l.circle) {
      l.cx = std::clamp(l.cx + du, 0.0, 1.0);
      l.cy = std::clamp(l.cy + dv, 0.0, 1.0);
    } else {
      l.x = std::clamp(l.x + du, 0.0, 1.0 - l.w);
      l.y = std::clamp(l.y + dv, 0.0, 1.0 - l.h);
    }
    apply_edit();
    return;
  }
  // Orbit: 0.4 degree a pixel.
  auto& c = s_.scene.camera;
  c.view.clear();
  c.azimuth_deg -= 0.4 * dx;
  c.elevation_deg = std::clamp(c.elevation_deg + 0.4 * dy, -89.0, 89.0);
  s_.set_azimuth_offset(0);
  dirty_ = true;
}

void Viewer::on_scroll(double dy) {
  if (!loaded_) return;
  double x, y;
  pointer(x, y);
  if (over_ui(x, y)) return;
  const int lens = lens_at(x, y);
  if (lens >= 0 && s_.scene.lenses[size_t(lens)].circle) {
    auto& l = s_.scene.lenses[size_t(lens)];
    l.r = std::clamp(l.r * (dy > 0 ? 1.1 : 1 / 1.1), 0.01, 0.5);  // the wheel over a lens resizes it
    apply_edit();
    return;
  }
  auto& c = s_.scene.camera;  // zoom: a magnification, for every projection
  c.zoom = std::clamp(c.zoom * (dy > 0 ? 1.1 : 1 / 1.1), 0.05, 200.0);
  s_.set_azimuth_offset(0);
  dirty_ = true;
}

// The context mode's screen points (its schema's first screen_points parameter: the control points
// of a multi-wavelength mode's λ), or null.
nlohmann::json* Viewer::wavelength_points() {
  nlohmann::json* p = context_params();
  const plugin::ModeSchema* schema = schema_of(s_.context);
  if (!p || !schema) return nullptr;
  for (const auto& q : schema->params())
    if (q.type == "screen_points") {
      if (!p->contains(q.name) && q.default_value.is_array()) (*p)[q.name] = q.default_value;
      if (!(*p)[q.name].is_array()) return nullptr;
      return &(*p)[q.name];
    }
  return nullptr;
}

// The control point whose marker is within 10 pixels of (x, y) (window pixels), or -1.
int Viewer::wavelength_point_at(double x, double y) {
  const nlohmann::json* pts = wavelength_points();
  if (!pts) return -1;
  for (size_t i = 0; i < pts->size(); ++i) {
    const double px = (*pts)[i][0].get<double>() * extent_.width, py = (*pts)[i][1].get<double>() * extent_.height;
    if (std::hypot(px - x, py - y) <= 10.0) return int(i);
  }
  return -1;
}

// A new control point at (u, v) (normalised), with the λ of the nearest existing point: the image
// does not change until the user gives the new point its own λ.
Status Viewer::add_wavelength_point(double u, double v) {
  nlohmann::json* pts = wavelength_points();
  if (!pts) return input_error(fmt::format("the mode {} has no wavelength control points", s_.context));
  if (pts->size() >= 32) return input_error("at most 32 wavelength control points");
  double lambda = 1.0, best = 1e300;
  for (const auto& q : *pts) {
    const double d = std::hypot(q[0].get<double>() - u, q[1].get<double>() - v);
    if (d < best) best = d, lambda = q[2].get<double>();
  }
  pts->push_back({std::clamp(u, 0.0, 1.0), std::clamp(v, 0.0, 1.0), lambda});
  spdlog::info("wavelength control point {} at ({:.3f}, {:.3f}), lambda {}", pts->size(), u, v, lambda);
  return rebuild_modes();
}

Status Viewer::apply_transfer_function(std::vector<scene::TfPoint> points) {
  IFO_TRY(tf, scene::TransferFunction::create(std::move(points)));
  s_.scene.transfer_function = tf;
  s_.renderer->set_transfer_function(tf);
  dirty_ = true;
  return Ok{};
}

// `points`: (data value, f) as the scene file stores them.
Status Viewer::apply_index_map(std::vector<std::pair<double, double>> points) {
  scene::IndexMapSpec spec;
  spec.points = std::move(points);
  IFO_TRY(m, resolve_index_map(spec, s_.medium, s_.stats));
  s_.scene.index_map = spec;
  s_.index_map = m;
  s_.renderer->set_index_map(m);
  dirty_ = true;
  return Ok{};
}

// Opacity is per voxel length and spans decades (0.002 for a faint medium, 0.7 for a membrane):
// the canvas shows it on a log scale from 1e-4 to 1, and the bottom edge is 0.
namespace {
double opacity_to_y(double a) { return a <= 1e-4 ? 0.0 : std::clamp((std::log10(a) + 4.0) / 4.0, 0.0, 1.0); }
double y_to_opacity(double y) { return y <= 0.01 ? 0.0 : std::pow(10.0, 4.0 * y - 4.0); }
ImU32 rgb_colour(const std::array<double, 4>& c) {
  return IM_COL32(int(255 * std::clamp(c[0], 0.0, 1.0)), int(255 * std::clamp(c[1], 0.0, 1.0)),
                  int(255 * std::clamp(c[2], 0.0, 1.0)), 255);
}
}  // namespace

void Viewer::edit_transfer_function() {
  auto tf = s_.scene.transfer_function.points();
  std::vector<CurvePoint> pts;
  for (const auto& p : tf) pts.push_back({p.t, opacity_to_y(p.rgba[3]), rgb_colour(p.rgba)});
  const size_t n_before = pts.size();
  bool changed = tf_editor_.draw("tf", pts, histogram_, 110.0f, 2, size_t(scene::TransferFunction::kMaxPoints));
  ImGui::TextDisabled("opacity per voxel, log scale; click adds, right-click removes");
  if (changed) {
    std::vector<scene::TfPoint> out;
    if (pts.size() == n_before) {
      for (size_t i = 0; i < pts.size(); ++i) {
        scene::TfPoint q = tf[i];
        q.t = pts[i].x;
        q.rgba[3] = y_to_opacity(pts[i].y);
        out.push_back(q);
      }
    } else {
      // A point came or went: colours of the kept points stay, a new one takes the function's own
      // colour at its place.
      for (const auto& cp : pts) {
        scene::TfPoint q;
        q.t = cp.x;
        const auto c = s_.scene.transfer_function.evaluate(cp.x);
        q.rgba = {c[0], c[1], c[2], y_to_opacity(cp.y)};
        for (const auto& old : tf)
          if (old.t == cp.x) q.rgba = {old.rgba[0], old.rgba[1], old.rgba[2], y_to_opacity(cp.y)};
        out.push_back(q);
      }
    }
    tf = out;
    if (auto st = apply_transfer_function(out); !st) spdlog::error("{}", st.error().message);
  }
  const int sel = tf_editor_.selected();
  if (sel >= 0 && size_t(sel) < tf.size()) {
    auto q = tf[size_t(sel)];
    float rgb[3] = {float(q.rgba[0]), float(q.rgba[1]), float(q.rgba[2])};
    float a = float(q.rgba[3]), t = float(q.t);
    bool edit = ImGui::ColorEdit3("colour", rgb);
    edit |= ImGui::DragFloat("opacity", &a, 0.0005f, 0.0f, 1.0f, "%.4f");
    edit |= ImGui::DragFloat("t", &t, 0.002f, 0.0f, 1.0f, "%.3f");
    if (edit) {
      q.rgba = {rgb[0], rgb[1], rgb[2], std::clamp(double(a), 0.0, 1.0)};
      const double lo = sel > 0 ? tf[size_t(sel) - 1].t : 0.0, hi = size_t(sel) + 1 < tf.size() ? tf[size_t(sel) + 1].t : 1.0;
      q.t = std::clamp(double(t), lo, hi);
      tf[size_t(sel)] = q;
      if (auto st = apply_transfer_function(tf); !st) spdlog::error("{}", st.error().message);
    }
  }
}

void Viewer::edit_index_map() {
  // The curve in data units: the linear default becomes its two end points on the first edit.
  std::vector<std::pair<double, double>> curve = s_.scene.index_map.points;
  const double dmin = s_.stats.min, dmax = s_.stats.max > s_.stats.min ? s_.stats.max : s_.stats.min + 1;
  if (curve.empty()) {
    const auto& sp = s_.scene.index_map;
    curve = {{sp.lo.value_or(dmin), 0.0}, {sp.hi.value_or(dmax), sp.delta_n}};
  }
  double fmax = 0;
  for (const auto& [D, f] : curve) fmax = std::max(fmax, std::abs(f));
  if (!index_editor_.dragging() || index_range_ <= 0) index_range_ = std::max(0.01, 1.5 * fmax);
  std::vector<CurvePoint> pts;
  for (const auto& [D, f] : curve)
    pts.push_back({std::clamp((D - dmin) / (dmax - dmin), 0.0, 1.0), std::clamp(f / index_range_, 0.0, 1.0),
                   IM_COL32(120, 200, 255, 255)});
  if (index_editor_.draw("index", pts, histogram_, 90.0f, 2, size_t(scene::IndexMap::kMaxPoints))) {
    std::vector<std::pair<double, double>> out;
    for (const auto& cp : pts) out.emplace_back(dmin + cp.x * (dmax - dmin), cp.y * index_range_);
    if (auto st = apply_index_map(out); !st) spdlog::error("{}", st.error().message);
    curve = out;
  }
  ImGui::TextDisabled("f = n - n(medium), 0 to %.3f; 0 adds no optical path", index_range_);
  // Scaling the whole curve: the specimen's index contrast.
  float contrast = float(fmax);
  if (ImGui::DragFloat("max f", &contrast, 0.0005f, 0.0f, 1.0f, "%.4f") && fmax > 0) {
    for (auto& [D, f] : curve) f *= double(contrast) / fmax;
    if (auto st = apply_index_map(curve); !st) spdlog::error("{}", st.error().message);
  }
}

void Viewer::edit_wavelength_points() {
  nlohmann::json* pts = wavelength_points();
  if (!pts) return;
  ImGui::TextDisabled("Ctrl+click on the image adds a point; drag a marker to move it");
  bool changed = false;
  for (size_t i = 0; i < pts->size(); ++i) {
    ImGui::PushID(int(i) + 1000);
    float lambda = (*pts)[i][2].get<float>();
    if (ImGui::SliderFloat(fmt::format("point {} ({:.2f}, {:.2f})", i + 1, (*pts)[i][0].get<double>(),
                                       (*pts)[i][1].get<double>()).c_str(),
                           &lambda, 0.01f, 20.0f, "%.3f", ImGuiSliderFlags_Logarithmic)) {
      (*pts)[i][2] = double(lambda);
      changed = true;
    }
    if (pts->size() > 1) {
      ImGui::SameLine();
      if (ImGui::SmallButton("x")) {
        pts->erase(i);
        ImGui::PopID();
        changed = true;
        break;
      }
    }
    ImGui::PopID();
  }
  if (changed) apply_edit();
}

// Each control point's marker on the image, with its λ.
void Viewer::draw_wavelength_markers() {
  const nlohmann::json* pts = wavelength_points();
  if (!pts) return;
  ImDrawList* dl = ImGui::GetBackgroundDrawList();
  for (size_t i = 0; i < pts->size(); ++i) {
    const ImVec2 p(float((*pts)[i][0].get<double>() * extent_.width), float((*pts)[i][1].get<double>() * extent_.height));
    dl->AddCircle(p, 7.0f, IM_COL32(0, 0, 0, 255), 0, 3.0f);
    dl->AddCircle(p, 7.0f, IM_COL32(255, 255, 255, 255), 0, 1.5f);
    const std::string label = fmt::format("{:.3g}", (*pts)[i][2].get<double>());
    dl->AddText(ImVec2(p.x + 9, p.y - 7), IM_COL32(255, 255, 255, 255), label.c_str());
  }
}

// A mode's parameters (the context's or a lens's), one widget each, from the mode's schema: the
// panel knows no mode. Screen points are placed on the image (edit_wavelength_points), maps are
// shown as they are.
bool edit_mode_params(const plugin::ModeSchema& schema, nlohmann::json& p) {
  bool changed = false;
  for (const auto& q : schema.params()) {
    const char* name = q.name.c_str();
    const nlohmann::json value = p.contains(q.name) ? p[q.name] : q.default_value;
    const std::string label = q.unit.empty() ? q.name : q.name + " (" + q.unit + ")";
    if (q.type == "number" && value.is_number()) {
      float x = value.get<float>();
      if (ImGui::SliderFloat(label.c_str(), &x, float(q.ui_min), float(q.ui_max), "%.3f",
                             q.ui_log ? ImGuiSliderFlags_Logarithmic : 0) &&
          plugin::ModeSchema::check(q, x).empty())
        p[q.name] = x, changed = true;
    } else if (q.type == "bool" && value.is_boolean()) {
      bool b = value.get<bool>();
      if (ImGui::Checkbox(label.c_str(), &b)) p[q.name] = b, changed = true;
    } else if (q.type == "choice" && value.is_string()) {
      const std::string cur = value.get<std::string>();
      if (ImGui::BeginCombo(label.c_str(), cur.c_str())) {
        for (const auto& c : q.choices)
          if (ImGui::Selectable(c.c_str(), c == cur) && c != cur) p[q.name] = c, changed = true;
        ImGui::EndCombo();
      }
    } else if (q.type == "length_or_auto" || q.type == "number_or_auto") {
      bool autol = !value.is_number();
      if (ImGui::Checkbox(fmt::format("automatic {}", name).c_str(), &autol)) {
        // Leaving "auto": the schema's default if it is a number, else 1.
        p[q.name] = autol ? nlohmann::json("auto") : q.default_value.is_number() ? q.default_value : nlohmann::json(1.0);
        changed = true;
      }
      if (!autol && value.is_number()) {
        float x = value.get<float>();
        if (ImGui::SliderFloat(label.c_str(), &x, float(q.ui_min), float(q.ui_max), "%.3f",
                               q.ui_log ? ImGuiSliderFlags_Logarithmic : 0) &&
            plugin::ModeSchema::check(q, x).empty())
          p[q.name] = x, changed = true;
      }
    } else if (q.type == "color" && value.is_array() && value.size() == 3) {
      float c[3] = {value[0].get<float>(), value[1].get<float>(), value[2].get<float>()};
      if (ImGui::ColorEdit3(label.c_str(), c)) p[q.name] = {c[0], c[1], c[2]}, changed = true;
    } else if (q.type == "map") {
      ImGui::TextWrapped("%s: %s", name, value.dump().c_str());
    }
    if (!q.doc.empty() && ImGui::IsItemHovered()) ImGui::SetTooltip("%s", q.doc.c_str());
  }
  return changed;
}

const plugin::ModeSchema* Viewer::schema_of(const std::string& mode) {
  auto loaded = s_.registry->load(mode);
  return loaded ? &loaded.value()->schema() : nullptr;
}

// A collapsing panel section, closed at first (unless a script opened it).
bool Viewer::section(const char* name) {
  if (open_sections_.erase(name)) ImGui::SetNextItemOpen(true);
  return ImGui::CollapsingHeader(name);
}

void Viewer::draw_ui() {
  presenter_->begin_ui();
  if (ImGui::IsKeyPressed(ImGui::GetKeyIndex(ImGuiKey_Tab))) show_panel_ = !show_panel_;
  if (glfwGetKey(window_, GLFW_KEY_F1) == GLFW_PRESS) show_help_ = true;
  draw_wavelength_markers();
  if (show_panel_) {
    ImGui::SetNextWindowPos(ImVec2(float(panel_x()), 0.0f), ImGuiCond_Always);
    ImGui::SetNextWindowSize(ImVec2(float(kPanelWidth), float(extent_.height)), ImGuiCond_Always);
    ImGui::Begin("Interfero", nullptr, ImGuiWindowFlags_NoMove | ImGuiWindowFlags_NoResize);
    ImGui::Text("%dx%d%s: %.1f ms", render_w_, render_h_, low_res_shown_ ? " (dragging: reduced)" : "", render_ms_);
    ImGui::TextWrapped("F1 keys, Tab panel, F12 screenshot, Ctrl+S save");
    if (ImGui::SmallButton(dock_left_ ? "dock right" : "dock left")) dock_left_ = !dock_left_;
    for (const std::string* e : {&render_error_, &edit_error_}) {
      if (e->empty()) continue;
      ImGui::PushStyleColor(ImGuiCol_Text, ImVec4(1.0f, 0.4f, 0.4f, 1.0f));
      ImGui::TextWrapped("%s", e->c_str());
      ImGui::PopStyleColor();
    }
    if (ImGui::CollapsingHeader("Mode", ImGuiTreeNodeFlags_DefaultOpen)) {
      for (const auto& m : s_.scene.modes)
        if (ImGui::RadioButton(m.name.c_str(), s_.context == m.name)) {
          s_.context = m.name;
          apply_edit();
        }
      if (nlohmann::json* p = context_params(); p && schema_of(s_.context)) {
        if (edit_mode_params(*schema_of(s_.context), *p)) apply_edit();
        if (wavelength_points()) edit_wavelength_points();
      }
    }
    if (section("Scene file")) {
      if (scene_path_[0] == 0) {
        const std::string def = scene_file_.empty() ? "out/view/scene.json" : scene_file_;
        std::snprintf(scene_path_.data(), scene_path_.size(), "%s", def.c_str());
      }
      ImGui::InputText("file", scene_path_.data(), scene_path_.size());
      if (ImGui::Button("load")) {
        const Status st = load_scene_file(scene_path_.data());
        scene_io_message_ = st ? "loaded" : st.error().message;
      }
      ImGui::SameLine();
      if (ImGui::Button("save")) {
        const Status st = save_scene(scene_path_.data());
        scene_io_message_ = st ? "saved" : st.error().message;
      }
      if (!scene_io_message_.empty()) ImGui::TextWrapped("%s", scene_io_message_.c_str());
    }
    if (section("Transfer function (DVR)")) edit_transfer_function();
    if (section("Refractive index map")) edit_index_map();
    if (ImGui::CollapsingHeader("Camera", ImGuiTreeNodeFlags_DefaultOpen)) {
      auto& c = s_.scene.camera;
      bool changed = ImGui::Checkbox("orthographic", &c.orthographic);
      const char* views[] = {"+x", "-x", "+y", "-y", "+z", "-z"};
      for (int i = 0; i < 6; ++i) {
        if (i) ImGui::SameLine();
        if (ImGui::Button(views[i])) c.view = views[i], changed = true;
      }
      if (ImGui::Button("reset")) c = scene::CameraSpec{}, changed = true;
      ImGui::SameLine();
      ImGui::Text("zoom %.2f, pan %.2f %.2f", c.zoom, c.pan[0], c.pan[1]);
      if (changed) {
        s_.set_azimuth_offset(0);
        dirty_ = true;
      }
    }
    if (ImGui::CollapsingHeader("Lenses", ImGuiTreeNodeFlags_DefaultOpen)) {
      bool changed = false;
      for (size_t i = 0; i < s_.scene.lenses.size(); ++i) {
        auto& l = s_.scene.lenses[i];
        ImGui::PushID(int(i));
        if (ImGui::BeginCombo(fmt::format("lens {} ({})", i + 1, l.circle ? "circle" : "rect").c_str(), l.mode.c_str())) {
          for (const auto& m : s_.scene.modes)
            if (ImGui::Selectable(m.name.c_str(), m.name == l.mode) && m.name != l.mode) {
              l.mode = m.name;
              l.params = m.params;
              changed = true;
            }
          ImGui::EndCombo();
        }
        if (l.circle) {
          float r = float(l.r);
          if (ImGui::SliderFloat("radius", &r, 0.01f, 0.5f)) l.r = r, changed = true;
        }
        const plugin::ModeSchema* ls = schema_of(l.mode);
        if (ls && !ls->params().empty() && ImGui::TreeNode("parameters")) {
          changed |= edit_mode_params(*ls, l.params);
          ImGui::TreePop();
        }
        if (ImGui::Button("remove")) {
          s_.scene.lenses.erase(s_.scene.lenses.begin() + long(i));
          changed = true;
          ImGui::PopID();
          break;
        }
        ImGui::PopID();
      }
      if (ImGui::Button("add a lens")) {
        scene::LensSpec l;
        // The scene's first mode other than the context (the context itself when it is the only one).
        l.mode = s_.context;
        for (const auto& m : s_.scene.modes)
          if (m.name != s_.context) {
            l.mode = m.name;
            break;
          }
        for (const auto& m : s_.scene.modes)
          if (m.name == l.mode) l.params = m.params;
        l.r = 0.15;
        s_.scene.lenses.push_back(l);
        changed = true;
      }
      if (changed) apply_edit();
    }
    if (section("Specimen slicer")) {
      bool on = s_.scene.slicer.has_value();
      bool changed = ImGui::Checkbox("slab", &on);
      if (changed) {
        if (on) {
          scene::SlicerSpec sp;
          sp.thickness = 0.25 * s_.volume.extent()[2];
          s_.scene.slicer = sp;
        } else {
          s_.scene.slicer.reset();
        }
      }
      if (s_.scene.slicer) {
        auto& sp = *s_.scene.slicer;
        const float ext = float(std::max({s_.volume.extent()[0], s_.volume.extent()[1], s_.volume.extent()[2]}));
        float centre = float(sp.center), thick = float(sp.thickness);
        float rot[3] = {float(sp.rotation_deg[0]), float(sp.rotation_deg[1]), float(sp.rotation_deg[2])};
        if (ImGui::SliderFloat("centre", &centre, -0.5f * ext, 0.5f * ext)) sp.center = centre, changed = true;
        if (ImGui::SliderFloat("thickness", &thick, 0.5f, ext)) sp.thickness = thick, changed = true;
        if (ImGui::SliderFloat3("rotation", rot, -180.0f, 180.0f)) {
          sp.rotation_deg = {rot[0], rot[1], rot[2]};
          sp.normal.reset();
          changed = true;
        }
        changed |= slicer_view_.draw(sp, s_.volume.extent(), s_.frame.camera.forward, s_.volume.unit, 150.0f);
      }
      if (changed) apply_edit();
    }
    ImGui::End();
  }
  if (show_help_) {
    ImGui::Begin("Keys", &show_help_);
    ImGui::Text("drag: orbit the camera (over a lens: move the lens; over a lambda marker: move it)");
    ImGui::Text("right or middle drag, or Shift+drag: pan   wheel: zoom (over a circular lens: resize it)");
    ImGui::Text("Ctrl+click (multi-wavelength modes): a wavelength control point there");
    ImGui::Text("Tab: hide or show the panel   F12: screenshot (PNG and EXR)");
    ImGui::Text("Ctrl+S: save the scene (atomically)   Esc: quit");
    ImGui::End();
  }
  ImGui::Render();
}

Status Viewer::screenshot(const fs::path& png) {
  // The composed frame at full size (a drag's half-size frame is refined first).
  if (low_res_shown_ || dirty_) {
    interacting_ = false;
    IFO_TRY_STATUS(render_scene());
  }
  // The same files as `render`'s composite: the lenses over the context mode, PNG and EXR. The
  // frame is on the device: rendering it again with its images read back runs no pass.
  IFO_TRY(frame, s_.renderer->render(s_.frame));
  for (const auto& img : frame) warn_if_phase_lost(img);
  IFO_TRY(rgba, device_composite(s_, frame));
  fs::path exr = png;
  exr.replace_extension(".exr");
  IFO_TRY_STATUS(write_composite(s_, frame, rgba, png.has_parent_path() ? png.parent_path() : fs::path("."),
                                 png.stem().string()));
  spdlog::info("screenshot: {} and {}", png.string(), exr.string());
  return Ok{};
}

Status Viewer::save_scene(const fs::path& file) {
  for (const auto& in : s_.inputs)
    if (io::same_file(in, file) && file.extension() != ".json")
      return input_error(fmt::format("{}: is an input of this session, not a scene file", file.string()));
  std::error_code ec;
  if (file.has_parent_path()) fs::create_directories(file.parent_path(), ec);
  // A scene file names its volume relative to its own folder (load_scene resolves it so): the path
  // held here is relative to the working folder, so it is rewritten for where the file goes.
  scene::Scene out = s_.scene;
  if (!out.volume.file.empty()) {
    const fs::path volume = fs::absolute(out.volume.file, ec), base = fs::absolute(file, ec).parent_path();
    if (!ec) out.volume.file = volume.lexically_proximate(base).string();
  }
  IFO_TRY_STATUS(save_atomically(file, scene::scene_to_json(out).dump(2) + "\n"));
  spdlog::info("saved the scene to {}", file.string());
  return Ok{};
}

// Script commands (one a line, `#` starts a comment), each run after a frame is shown:
//   wait N | wait-drag | wait-input N | mode NAME | lens add MODE CX CY R | lens move I CX CY | lens resize I R |
//   lens set I KEY VALUE | lens remove I | slab CENTRE THICKNESS | slab off | orbit DAZ DEL | view +x | ortho on|off |
//   zoom FACTOR | pan DX DY (image heights) | set KEY VALUE (a context-mode parameter) | drag DX DY |
//   tf-opacity I A (control point I's opacity) | index-scale F (the index curve times F) |
//   wl-point U V (a λ control point, as Ctrl+click) | wl-set I LAMBDA | slab-plane 0|1 POS |
//   load FILE (a scene) | resize W H | dock left|right | panel on|off | open SECTION | grab FILE (the window as shown) | screenshot FILE | save FILE | measure-drag N | measure-frame N | measure-lambda | copy FROM TO |
//   sleep MS | expect-error TEXT | quit
Status Viewer::run_script_line(const std::string& line) {
  std::istringstream in(line);
  std::string cmd;
  in >> cmd;
  auto bad = [&] { return input_error(fmt::format("{}: cannot run '{}'", opt_.script, line)); };
  if (cmd == "wait") {
    int n = 0;
    if (!(in >> n) || n < 0) return bad();
    wait_frames_ = n;
  } else if (cmd == "wait-drag") {
    waiting_drag_ = true;
    wait_inputs_ = 0;
    wait_drag_since_ = Clock::now();
  } else if (cmd == "wait-input") {
    // Until the window system has delivered N drags or placed points in all (at most 30 s).
    if (!(in >> wait_inputs_) || wait_inputs_ < 1) return bad();
    waiting_drag_ = true;
    wait_drag_since_ = Clock::now();
  } else if (cmd == "mode") {
    std::string m;
    in >> m;
    if (std::none_of(s_.scene.modes.begin(), s_.scene.modes.end(), [&](const auto& x) { return x.name == m; }))
      return input_error(fmt::format("{}: the scene has no mode '{}'", opt_.script, m));
    s_.context = m;
    return rebuild_modes();
  } else if (cmd == "lens") {
    std::string what;
    in >> what;
    if (what == "add") {
      scene::LensSpec l;
      if (!(in >> l.mode >> l.cx >> l.cy >> l.r)) return bad();
      for (const auto& m : s_.scene.modes)
        if (m.name == l.mode) l.params = m.params;
      s_.scene.lenses.push_back(l);
    } else {
      size_t i = 0;
      if (!(in >> i) || i >= s_.scene.lenses.size()) return bad();
      auto& l = s_.scene.lenses[i];
      if (what == "move" && !(in >> l.cx >> l.cy)) return bad();
      if (what == "resize" && !(in >> l.r)) return bad();
      if (what == "set") {  // a lens's own parameter, as its panel sets it
        std::string key;
        double value = 0;
        if (!(in >> key >> value)) return bad();
        l.params[key] = value;
      }
      if (what == "remove") s_.scene.lenses.erase(s_.scene.lenses.begin() + long(i));
      if (what != "move" && what != "resize" && what != "remove" && what != "set") return bad();
    }
    return rebuild_modes();
  } else if (cmd == "slab") {
    std::string a;
    in >> a;
    if (a == "off") {
      s_.scene.slicer.reset();
    } else {
      scene::SlicerSpec sp;
      try {
        sp.center = std::stod(a);
      } catch (...) {
        return bad();
      }
      if (!(in >> sp.thickness)) return bad();
      s_.scene.slicer = sp;
    }
    return rebuild_modes();
  } else if (cmd == "orbit") {
    double da = 0, de = 0;
    if (!(in >> da >> de)) return bad();
    s_.scene.camera.view.clear();
    s_.scene.camera.azimuth_deg += da;
    s_.scene.camera.elevation_deg = std::clamp(s_.scene.camera.elevation_deg + de, -89.0, 89.0);
    s_.set_azimuth_offset(0);
    dirty_ = true;
  } else if (cmd == "view") {
    in >> s_.scene.camera.view;
    s_.set_azimuth_offset(0);
    dirty_ = true;
  } else if (cmd == "ortho") {
    std::string a;
    in >> a;
    s_.scene.camera.orthographic = a == "on";
    s_.set_azimuth_offset(0);
    dirty_ = true;
  } else if (cmd == "zoom") {
    double f = 1;
    if (!(in >> f) || !(f > 0)) return bad();
    s_.scene.camera.zoom = std::clamp(s_.scene.camera.zoom * f, 0.05, 200.0);
    s_.set_azimuth_offset(0);
    dirty_ = true;
  } else if (cmd == "pan") {
    double dx = 0, dy = 0;
    if (!(in >> dx >> dy)) return bad();
    auto& c = s_.scene.camera;
    c.pan = {c.pan[0] + dx, c.pan[1] + dy};
    s_.set_azimuth_offset(0);
    dirty_ = true;
  } else if (cmd == "tf-opacity") {
    size_t i = 0;
    double a = 0;
    auto pts = s_.scene.transfer_function.points();
    if (!(in >> i >> a) || i >= pts.size()) return bad();
    pts[i].rgba[3] = a;
    return apply_transfer_function(pts);
  } else if (cmd == "index-scale") {
    double f = 0;
    if (!(in >> f) || !std::isfinite(f)) return bad();
    auto& sp = s_.scene.index_map;
    std::vector<std::pair<double, double>> curve = sp.points;
    if (curve.empty()) curve = {{sp.lo.value_or(s_.stats.min), 0.0}, {sp.hi.value_or(s_.stats.max), sp.delta_n}};
    for (auto& [D, v] : curve) v *= f;
    return apply_index_map(curve);
  } else if (cmd == "wl-point") {
    double u = 0, v = 0;
    if (!(in >> u >> v)) return bad();
    return add_wavelength_point(u, v);
  } else if (cmd == "wl-set") {
    size_t i = 0;
    double l = 0;
    nlohmann::json* pts = wavelength_points();
    if (!pts || !(in >> i >> l) || i >= pts->size() || !(l > 0)) return bad();
    (*pts)[i][2] = l;
    return rebuild_modes();
  } else if (cmd == "slab-plane") {
    int k = 0;
    double pos = 0;
    if (!s_.scene.slicer || !(in >> k >> pos) || (k != 0 && k != 1)) return bad();
    auto pl = slab_planes(*s_.scene.slicer);
    pl[size_t(k)] = pos;
    set_slab_planes(*s_.scene.slicer, pl[0], pl[1], 1e-3);
    return rebuild_modes();
  } else if (cmd == "grab") {
    // The window as shown (image, panels, markers), on the next frame.
    if (!(in >> grab_file_)) return bad();
    if (!presenter_->can_grab()) return input_error("this window system's swapchain cannot be read back (grab)");
  } else if (cmd == "panel") {
    std::string a;
    in >> a;
    if (a != "on" && a != "off") return bad();
    show_panel_ = a == "on";
  } else if (cmd == "open") {
    // Opens a panel section (tests and demos: the editors are closed by default).
    std::string section;
    std::getline(in, section);
    section.erase(0, section.find_first_not_of(' '));
    open_sections_.insert(section);
  } else if (cmd == "resize") {
    // The window (as a user's drag of its corner would); the next frames follow its new size.
    int w = 0, h = 0;
    if (!(in >> w >> h) || w < 64 || h < 64 || w > 8192 || h > 8192) return bad();
    glfwSetWindowSize(window_, w, h);
    wait_frames_ = 2;  // let the window system deliver the new size
  } else if (cmd == "dock") {
    std::string side;
    in >> side;
    if (side != "left" && side != "right") return bad();
    dock_left_ = side == "left";
  } else if (cmd == "set" || cmd == "edit") {
    // `set`: a script's own change (a failure stops the script); `edit`: the same change as the
    // panel makes it (a failure is shown in the panel and undone).
    std::string key, value;
    if (!(in >> key >> value)) return bad();
    nlohmann::json* p = context_params();
    if (!p) return bad();
    if (value == "auto") (*p)[key] = "auto";
    else {
      try {
        (*p)[key] = std::stod(value);
      } catch (...) {
        return bad();
      }
    }
    if (cmd == "edit") {
      apply_edit();
      return Ok{};
    }
    return rebuild_modes();
  } else if (cmd == "drag") {
    double dx = 0, dy = 0;
    if (!(in >> dx >> dy)) return bad();
    dragging_ = true;
    drag_lens_ = -1;
    pointer(mx_, my_);
    on_cursor(mx_ + dx, my_ + dy);
    dragging_ = false;
  } else if (cmd == "screenshot") {
    std::string f;
    if (!(in >> f)) return bad();
    return screenshot(f);
  } else if (cmd == "save") {
    std::string f;
    if (!(in >> f)) return bad();
    return save_scene(f);
  } else if (cmd == "load") {
    std::string f;
    if (!(in >> f)) return bad();
    return load_scene_file(f);
  } else if (cmd == "measure-drag") {
    // N frames of a drag (2 degrees each), each rendered and presented as the loop would.
    int n = 0;
    if (!(in >> n) || n < 1) return bad();
    std::vector<double> ms;
    for (int i = 0; i < n; ++i) {
      const auto t0 = Clock::now();
      interacting_ = true;
      last_input_ = Clock::now();
      s_.scene.camera.view.clear();
      s_.scene.camera.azimuth_deg += 2.0;
      s_.set_azimuth_offset(0);
      glfwPollEvents();
      draw_ui();
      IFO_TRY_STATUS(render_scene());
      IFO_TRY_STATUS(present());
      ms.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
      adapt_drag_size(ms.back());
    }
    std::sort(ms.begin(), ms.end());
    const double med = ms[ms.size() / 2];
    spdlog::info("measure-drag: {} frames at {}x{} ({}), median {:.1f} ms a frame = {:.1f} frames/s", n, render_w_,
                 render_h_, s_.context, med, 1000.0 / med);
    interacting_ = false;
    dirty_ = true;
  } else if (cmd == "measure-frame") {
    // N full-resolution frames, each after a camera turn of 0.5 degree (the frame a drag refines
    // to when it stops): rays cast anew, composed and presented.
    int n = 0;
    if (!(in >> n) || n < 1) return bad();
    std::vector<double> ms;
    for (int i = 0; i < n; ++i) {
      const auto t0 = Clock::now();
      interacting_ = false;
      s_.scene.camera.view.clear();
      s_.scene.camera.azimuth_deg += 0.5;
      s_.set_azimuth_offset(0);
      glfwPollEvents();
      draw_ui();
      IFO_TRY_STATUS(render_scene());
      IFO_TRY_STATUS(present());
      ms.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
    }
    std::sort(ms.begin(), ms.end());
    spdlog::info("measure-frame: {} frames at {}x{} ({}, {} lenses), median {:.1f} ms a frame", n, render_w_, render_h_,
                 s_.context, s_.scene.lenses.size(), ms[ms.size() / 2]);
    dirty_ = true;
  } else if (cmd == "measure-lambda") {
    // From a λ change to the frame on screen (the rays are not cast again).
    nlohmann::json* p = context_params();
    if (!p) return bad();
    if (dirty_ || low_res_shown_) {
      interacting_ = false;
      IFO_TRY_STATUS(render_scene());
    }
    std::vector<double> ms;
    for (int i = 0; i < 5; ++i) {
      const auto t0 = Clock::now();
      (*p)["wavelength"] = 1.0 + 0.37 * i;
      IFO_TRY_STATUS(rebuild_modes());
      draw_ui();
      IFO_TRY_STATUS(render_scene());
      IFO_TRY_STATUS(present());
      ms.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
    }
    std::sort(ms.begin(), ms.end());
    spdlog::info("measure-lambda: a wavelength change is on screen in {:.1f} ms (median of 5) at {}x{} ({})", ms[2],
                 render_w_, render_h_, s_.context);
  } else if (cmd == "copy") {
    // Tests of hot reload: replace a shader file as an editor would.
    std::string from, to;
    if (!(in >> from >> to)) return bad();
    std::error_code ec;
    const auto before = fs::exists(to, ec) ? fs::last_write_time(to, ec) : fs::file_time_type{};
    fs::copy_file(from, to, fs::copy_options::overwrite_existing, ec);
    if (ec) return input_error(fmt::format("{}: cannot copy {} to {} ({})", opt_.script, from, to, ec.message()));
    if (fs::last_write_time(to, ec) <= before) fs::last_write_time(to, before + std::chrono::seconds(1), ec);
  } else if (cmd == "sleep") {
    int ms = 0;
    if (!(in >> ms) || ms < 0 || ms > 60000) return bad();
    std::this_thread::sleep_for(std::chrono::milliseconds(ms));
  } else if (cmd == "expect-error") {
    // Tests of hot reload and of refused edits: the last frame's error, or the last edit's, must
    // contain TEXT (the viewer goes on).
    std::string text;
    std::getline(in, text);
    text.erase(0, text.find_first_not_of(' '));
    if (render_error_.find(text) == std::string::npos && edit_error_.find(text) == std::string::npos)
      return input_error(fmt::format("{}: expected an error containing '{}', got '{}'", opt_.script, text,
                                     render_error_.empty() ? edit_error_ : render_error_));
  } else if (cmd == "memory") {
    // Tests of long sessions: what the process and the renderer hold now.
    std::string label;
    in >> label;
    const render::ResourceStats st = s_.renderer->resource_stats();
    spdlog::info("memory {}: rss {} KiB, device {} KiB, graph images {} ({} KiB), read-back buffers {} ({} KiB), "
                 "pipelines {}, graph records {}",
                 label, resident_kib(), gpu::device_memory_in_use() >> 10, st.images, st.image_bytes >> 10, st.buffers,
                 st.buffer_bytes >> 10, st.pipelines, st.graph_records);
  } else if (cmd == "quit") {
    quit_ = true;
  } else {
    return bad();
  }
  return Ok{};
}

Status Viewer::run() {
  while (!glfwWindowShouldClose(window_) && !quit_) {
    const auto frame_start = Clock::now();
    glfwPollEvents();
    if (glfwGetKey(window_, GLFW_KEY_ESCAPE) == GLFW_PRESS) break;
    int fw = 0, fh = 0;
    glfwGetFramebufferSize(window_, &fw, &fh);
    if (fw == 0 || fh == 0) {
      glfwWaitEvents();
      continue;
    }
    IFO_TRY_STATUS(follow_window());
    // Idle for 0.25 s after a drag: refine to full resolution.
    if (interacting_ && !dragging_ && Clock::now() - last_input_ > std::chrono::milliseconds(250)) {
      interacting_ = false;
      dirty_ = true;
    }
    if (!interacting_ && low_res_shown_) dirty_ = true;
    // Hot reload: look at the shader folder twice a second (an unchanged folder costs a cached frame).
    if (!opt_.shader_dir.empty() && Clock::now() - last_shader_poll_ > std::chrono::milliseconds(500)) {
      last_shader_poll_ = Clock::now();
      dirty_ = true;
    }
    draw_ui();
    if (ImGui::GetIO().KeyCtrl && glfwGetKey(window_, GLFW_KEY_S) == GLFW_PRESS)
      IFO_TRY_STATUS(save_scene(scene_file_.empty() ? fs::path("out/view/scene.json") : fs::path(scene_file_)));
    if (glfwGetKey(window_, GLFW_KEY_F12) == GLFW_PRESS)
      IFO_TRY_STATUS(screenshot(fmt::format("out/view/screenshot-{}.png", ++screenshots_)));
    const bool rendered = dirty_ || images_out_.empty();
    if (rendered) IFO_TRY_STATUS(render_scene());
    IFO_TRY_STATUS(present());
    if (rendered) adapt_drag_size(std::chrono::duration<double, std::milli>(Clock::now() - frame_start).count());
    ++frame_;
    // The script advances one command a frame, unless it waits.
    if (waiting_drag_) {
      const bool done = wait_inputs_ > 0 ? real_inputs_ >= wait_inputs_ : real_drags_ > 0;
      if (done || Clock::now() - wait_drag_since_ > std::chrono::seconds(30)) {
        if (!done) spdlog::warn("wait-input: gave up after 30 s ({} drags, {} inputs)", real_drags_, real_inputs_);
        waiting_drag_ = false;
      }
    } else if (wait_frames_ > 0) {
      --wait_frames_;
    } else if (script_pos_ < script_.size()) {
      IFO_TRY_STATUS(run_script_line(script_[script_pos_++]));
    }
    if (opt_.frames > 0 && frame_ >= opt_.frames) {
      if (!opt_.screenshot.empty()) IFO_TRY_STATUS(screenshot(opt_.screenshot));
      break;
    }
    if (!dirty_ && !interacting_ && script_pos_ >= script_.size() && wait_frames_ == 0 && !waiting_drag_ &&
        opt_.frames == 0)
      glfwWaitEventsTimeout(0.1);  // nothing to do: sleep until input
  }
  return check_validation(s_);
}

Viewer* g_viewer = nullptr;

}  // namespace

Status cmd_view(const GlobalOptions& g, const RenderOptions& r, const ViewOptions& v) {
  // A long session frees and makes images of every frame size it is resized to (lavapipe keeps
  // small device images in malloc'd memory). glibc raises its mmap threshold after each large free,
  // so later blocks of a few MB come from the heap, whose fragments it keeps: resident memory then
  // grew by 130-180 MB over 50 window sizes and stayed there. A fixed threshold keeps blocks of
  // 1 MiB and more in their own mappings, which a free returns to the system.
  mallopt(M_MMAP_THRESHOLD, 1 << 20);
  if (!glfwInit()) return input_error("the viewer cannot open a window (no display? run it under xvfb-run)");
  struct GlfwGuard {
    ~GlfwGuard() { glfwTerminate(); }
  } guard;
  if (!glfwVulkanSupported()) return internal_error("GLFW finds no Vulkan loader");
  glfwWindowHint(GLFW_CLIENT_API, GLFW_NO_API);
  GLFWwindow* window = glfwCreateWindow(v.width, v.height, "Interfero", nullptr, nullptr);
  if (!window) return input_error("the viewer cannot open a window");
  struct WindowGuard {
    GLFWwindow* w;
    ~WindowGuard() { glfwDestroyWindow(w); }
  } wguard{window};
  gpu::ContextOptions co{g.validate, g.device, {}, {}};
  uint32_t n = 0;
  const char** ext = glfwGetRequiredInstanceExtensions(&n);
  for (uint32_t i = 0; i < n; ++i) co.instance_extensions.emplace_back(ext[i]);
  co.make_surface = [window](VkInstance inst) {
    VkSurfaceKHR surface = VK_NULL_HANDLE;
    return glfwCreateWindowSurface(inst, window, nullptr, &surface) == VK_SUCCESS ? surface : VK_NULL_HANDLE;
  };
  IFO_TRY(ctx, gpu::Context::create(co));
  RenderOptions ro = r;
  // Without a scene, the bundled specimen with every mode to switch between, each with the default
  // scene's parameters (the multi-wavelength modes need their control points).
  if (ro.scene_file.empty() && ro.modes.empty())
    for (const auto& m : bench_choices()["viewer_modes"]) ro.modes.push_back(m.get<std::string>());
  ro.default_params = true;
  int fw = 0, fh = 0;
  glfwGetFramebufferSize(window, &fw, &fh);
  ro.size = fmt::format("{}x{}", std::max(fw, 16), std::max(fh, 16));
  if (!v.shader_dir.empty()) {
    std::error_code ec;
    if (!fs::is_directory(v.shader_dir, ec))
      return input_error(fmt::format("--shader-dir {}: not a folder", v.shader_dir));
  }
  // The device first (the window shows the loading), then the session on it.
  Session s;
  s.ctx = std::move(ctx);
  Viewer viewer(window, s, v, r.scene_file);
  g_viewer = &viewer;
  // Installed before ImGui's backend, which chains to them after taking what it needs.
  glfwSetMouseButtonCallback(window, [](GLFWwindow*, int b, int a, int mods) {
    if (g_viewer) g_viewer->on_mouse_button(b, a, mods);
  });
  glfwSetCursorPosCallback(window, [](GLFWwindow*, double x, double y) {
    if (g_viewer) g_viewer->on_cursor(x, y);
  });
  glfwSetScrollCallback(window, [](GLFWwindow*, double, double y) {
    if (g_viewer) g_viewer->on_scroll(y);
  });
  Status st = viewer.init_display();
  if (st) st = viewer.load(g, ro);
  if (st) st = viewer.run();
  g_viewer = nullptr;
  return st;
}

}  // namespace interfero::ui
