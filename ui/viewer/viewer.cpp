// `interfero view`: the loop that ties the viewer's parts together. The presenter shows frames in
// the window, the model (the only code that edits the scene and the renderer) composes them on the
// device, interaction turns the mouse into the model's intents, the panel draws the editors, the
// script drives the model in tests. This file: the window's events, loading a scene behind a
// progress bar, and the frame loop.
#include <interfero/ui/viewer.hpp>

#include "interaction.hpp"
#include "notices.hpp"
#include "panel.hpp"
#include "presenter.hpp"
#include "script.hpp"
#include "viewer_model.hpp"

#include <interfero/app/assets.hpp>
#include <interfero/app/opd_difference.hpp>

#define GLFW_INCLUDE_VULKAN
#include <GLFW/glfw3.h>
#include <imgui.h>

#include <interfero/io/image_io.hpp>
#include <interfero/io/movie.hpp>

#include <spdlog/spdlog.h>

#include <chrono>
#include <deque>
#include <future>

#include <malloc.h>

namespace interfero::ui {

namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

class Viewer final : public ScriptHost {
 public:
  Viewer(GLFWwindow* w, app::Session& s, const ViewOptions& o, std::string scene_file)
      : window_(w), opt_(o), model_(s, std::move(scene_file), o.shader_dir),
        panel_(model_) {}
  // The window's swapchain and Dear ImGui: everything that needs the device but not the scene.
  Status init_display();
  // Reads the scene's volume on a worker thread while this one draws a progress bar, then starts
  // the session on the viewer's device.
  Status load(const app::GlobalOptions& g, const app::RenderOptions& r);
  Status run();

  // GLFW's callbacks forward here (input before the session is complete is ignored).
  void on_mouse_button(int button, int action, int mods);
  void on_cursor(double x, double y) {
    if (loaded_) input_.cursor(x, y);
  }
  void on_scroll(double dy) {
    if (loaded_) input_.scroll(dy, panel_.covers(input_.x(), int(extent_.width)));
  }
  void on_key(int key, int action, int mods);
  // The window was closed, or Esc pressed while loading.
  bool closing() const { return glfwWindowShouldClose(window_) || quit_; }

  // ScriptHost
  Result<double> frame() override;
  Status load_scene(const fs::path& file) override { return load_scene_file(file); }
  void resize_window(int width, int height) override { glfwSetWindowSize(window_, width, height); }
  bool can_grab() const override { return presenter_->can_grab(); }
  void grab_next(const std::string& png) override { grab_file_ = png; }
  Status record(const std::string& mp4, bool window = false) override;
  Panel& panel() override { return panel_; }
  void quit() override { quit_ = true; }

 private:
  // Replaces the session with another scene file's (its volume, modes, lenses); the old one stays
  // when the file cannot be loaded.
  Status load_scene_file(const fs::path& file);
  // Level `level` loads on a worker thread into `into` while the preview is in use.
  void load_level(int level, std::future<Result<app::Session>>& into, io::ReadProgress& progress);
  // A finer level, loaded, takes the preview's place: the scene as the user left it (camera,
  // modes, tools), and what the preview differed from it by is logged.
  Status refine(Result<app::Session> loaded);
  Status show_progress(const std::string& text, float fraction);
  // The keys pressed since the last frame, each acted on once (outside the ImGui frame).
  Status run_keys();
  Status follow_window();
  // The image's area: the window beside the panel (all of it when the panel is hidden).
  VkRect2D image_area() const;
  void layout();
  void draw_ui();
  Status present();

  GLFWwindow* window_;
  ViewOptions opt_;
  std::unique_ptr<Presenter> presenter_;
  VkExtent2D extent_{};
  ViewerModel model_;
  Interaction input_{model_};
  Panel panel_;
  std::unique_ptr<Script> script_;
  bool loaded_ = false;  // the session is complete
  // Behind a preview level (worker threads; no device work): full resolution, and, while it loads,
  // the next finer level when the levels are in the decode cache (they open at once).
  std::future<Result<app::Session>> full_, finer_;
  io::ReadProgress full_progress_, finer_progress_;
  Clock::time_point preview_start_;
  app::GlobalOptions g_;      // what the session was opened with (a scene loaded later reuses them)
  app::RenderOptions r_;
  std::string grab_file_;  // the next present also writes the window's image here (PNG)
  // Recording (F9, Shift+F9 with the panel, or the script's `record`), timed: movie frame k (at
  // kRecordFps) is the image shown at k / kRecordFps seconds after the start. A frame is written
  // once the next one is shown (or the recording stops), as many times as it stayed on screen.
  static constexpr double kRecordFps = 24;
  void add_to_recording(io::PngImage shown);
  // The held image into the movie until `due` frames are written.
  Status write_held(int64_t due);
  std::unique_ptr<io::MovieWriter> recording_;
  std::string recording_file_;
  bool recording_window_ = false;  // the window as shown (else the image's area)
  Clock::time_point recording_start_;
  io::PngImage recording_held_;    // the image on screen, not yet written
  int64_t recording_written_ = 0;  // movie frames written
  int recordings_ = 0;
  // The window's own keys, one action per press (GLFW_PRESS: a key held repeats, and is not
  // pressed again).
  enum class Key { Screenshot, Save, Record, RecordWindow, Panel, Help, Quit };
  std::deque<Key> keys_;
  Notices notices_;
  std::string title_;  // the window's, as last set by the loop
  Clock::time_point last_shader_poll_ = Clock::now();
  int frame_count_ = 0;
  bool quit_ = false;
  int screenshots_ = 0;
};

Status Viewer::init_display() {
  IFO_TRY(p, Presenter::create(window_, *model_.session_for_loading().ctx));
  presenter_ = std::move(p);
  extent_ = presenter_->extent();
  model_.set_display_bgra(presenter_->wants_bgra());
  script_ = std::make_unique<Script>(model_, input_, *this);
  if (!opt_.script.empty()) IFO_TRY_STATUS(script_->load(opt_.script));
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
  IFO_TRY(remade, presenter_->present(nullptr, {}));
  if (remade) extent_ = presenter_->extent();
  return Ok{};
}

VkRect2D Viewer::image_area() const {
  const int W = int(extent_.width), H = int(extent_.height);
  const int pw = panel_.width(W);
  return VkRect2D{{panel_.docked_left() ? pw : 0, 0}, {uint32_t(std::max(16, W - pw)), uint32_t(std::max(16, H))}};
}

void Viewer::layout() {
  const VkRect2D a = image_area();
  model_.set_viewport(a.offset.x, a.offset.y, int(a.extent.width), int(a.extent.height));
}

Status Viewer::load(const app::GlobalOptions& g, const app::RenderOptions& r) {
  glfwSetWindowTitle(window_, "Interfero - loading");
  io::ReadProgress progress;
  const auto t0 = Clock::now();
  // A scene loaded over a preview's pending full resolution: that one is no longer wanted.
  if (full_.valid()) (void)full_.get();
  if (finer_.valid()) (void)finer_.get();
  // A large volume's preview level first (app::RenderOptions::level -1: chosen from its size).
  app::RenderOptions first = r;
  first.level = opt_.preview_level;
  // The worker touches no device: the queue stays this thread's (presenting the progress frames).
  auto worker = std::async(std::launch::async, [&first, &progress] { return app::load_session(first, &progress); });
  const std::string what = r.volume_file.empty() ? (r.scene_file.empty() ? "the default specimen" : r.scene_file)
                                                 : r.volume_file;
  int frames = 0;
  do {
    glfwPollEvents();
    if (closing()) {
      // Closed (or Esc) while loading: the read stops at its next piece, and the viewer ends.
      progress.cancelled = true;
      IFO_TRY_STATUS(show_progress(fmt::format("Cancelling the load of {}", what), -1.0f));
      const auto t_cancel = Clock::now();
      (void)worker.get();
      spdlog::info("closed while loading {}: the load was cancelled ({:.2f} s after the close, {:.1f} of {:.1f} MB read)",
                   what, std::chrono::duration<double>(Clock::now() - t_cancel).count(), double(progress.done) / 1e6,
                   double(progress.total) / 1e6);
      return Ok{};
    }
    const uint64_t done = progress.done, total = progress.total;
    const double secs = std::chrono::duration<double>(Clock::now() - t0).count();
    const std::string text =
        total > 0 ? fmt::format("Loading {}: {:.0f} of {:.0f} MB read ({:.1f} s)", what, done / 1e6, total / 1e6, secs)
                  : fmt::format("Loading {} ({:.1f} s)", what, secs);
    IFO_TRY_STATUS(show_progress(text, total > 0 ? float(double(done) / double(total)) : -1.0f));
    ++frames;
  } while (worker.wait_for(std::chrono::milliseconds(50)) != std::future_status::ready);
  IFO_TRY(session, worker.get());
  if (closing()) return Ok{};  // (closed as the read ended: nothing is uploaded)
  const double read_s = std::chrono::duration<double>(Clock::now() - t0).count();
  app::Session& s = model_.session_for_loading();
  vkDeviceWaitIdle(s.ctx->device());  // (a scene loaded in the viewer replaces a session whose work is done)
  session.ctx = std::move(s.ctx);
  s = std::move(session);
  g_ = g;
  r_ = r;
  // The upload in slabs, each shown as it reaches the device; a close stops it.
  const auto t_upload = Clock::now();
  Status shown = Ok{};
  s.upload_progress = [&](uint64_t done, uint64_t total) {
    glfwPollEvents();
    if (closing()) return false;
    const double secs = std::chrono::duration<double>(Clock::now() - t_upload).count();
    const std::string text = fmt::format("Uploading {} to the device: {:.0f} of {:.0f} MB ({:.1f} s)", s.volume_label,
                                         double(done) / 1e6, double(total) / 1e6, secs);
    if (shown) shown = show_progress(text, total > 0 ? float(double(done) / double(total)) : -1.0f);
    spdlog::debug("upload: {:.1f} of {:.1f} MB shown", double(done) / 1e6, double(total) / 1e6);
    ++frames;
    return bool(shown);
  };
  IFO_TRY_STATUS(show_progress(fmt::format("Uploading {} to the device", s.volume_label), 0.0f));
  const Status started = app::start_session(s, g, r, nullptr);
  s.upload_progress = {};
  IFO_TRY_STATUS(shown);
  if (!started && closing()) {
    spdlog::info("closed while uploading {}: the upload was cancelled", s.volume_label);
    return Ok{};
  }
  IFO_TRY_STATUS(started);
  spdlog::info("loaded {} in {:.2f} s (read and checked in {:.2f} s, {:.1f} MB; {} progress frames shown)", s.volume_label,
               std::chrono::duration<double>(Clock::now() - t0).count(), read_s, double(progress.done) / 1e6, frames + 1);
  layout();
  IFO_TRY_STATUS(model_.session_started());
  loaded_ = true;
  glfwSetWindowTitle(window_, model_.title().c_str());
  if (s.level > 0) {
    spdlog::info("showing level {} of {}'s pyramid ({}x{}x{} voxels) while its full resolution loads", s.level, what,
                 s.volume->dims[0], s.volume->dims[1], s.volume->dims[2]);
    preview_start_ = Clock::now();
    load_level(0, full_, full_progress_);
    if (s.volume->mapped && s.level > 1) load_level(s.level - 1, finer_, finer_progress_);
  }
  return Ok{};
}

void Viewer::load_level(int level, std::future<Result<app::Session>>& into, io::ReadProgress& progress) {
  // (a level in the decode cache opens at once; a volume read whole is read once more, for full
  // resolution only)
  app::RenderOptions finer = r_;
  finer.level = level;
  progress.done = 0;
  progress.total = 0;
  progress.cancelled = false;
  into = std::async(std::launch::async, [finer, &progress] {
    const auto t0 = Clock::now();
    auto loaded = app::load_session(finer, &progress);
    spdlog::debug("level {} read and checked behind the preview in {:.2f} s", finer.level,
                  std::chrono::duration<double>(Clock::now() - t0).count());
    return loaded;
  });
}

Status Viewer::refine(Result<app::Session> loaded) {
  if (!loaded) {
    // The preview stays; the reason is the one line the user sees.
    spdlog::error("a finer level cannot be shown: {}", loaded.error().message);
    return Ok{};
  }
  app::Session& s = model_.session_for_loading();
  const int level = s.level;
  // The preview's frame as it is shown now, read back, against the full one's at the same camera;
  // both at a quarter of the pixels (a frame of a large volume streaming its bricks takes seconds).
  const auto compared = [](render::FrameSettings f) {
    f.width = std::max(16, f.width / 2);
    f.height = std::max(16, f.height / 2);
    return f;
  };
  IFO_TRY(before, s.renderer->render(compared(s.frame), app::written_outputs(s)));
  vkDeviceWaitIdle(s.ctx->device());
  app::Session full = std::move(loaded).value();
  full.scene = s.scene;  // (the user's edits of the preview)
  const auto preview_framing = s.framed;
  const int shown_w = s.frame.width, shown_h = s.frame.height;
  full.ctx = std::move(s.ctx);
  s = std::move(full);
  IFO_TRY_STATUS(app::start_session(s, g_, r_, nullptr));
  // (at the size shown: the image's area, which the options' window size is not)
  s.frame.width = shown_w;
  s.frame.height = shown_h;
  // The full resolution at the preview's camera, for the comparison; then framed anew (its occupied
  // extent is a little tighter than the level's), so that what is shown is what a direct load shows.
  const auto own_framing = s.framed;
  s.framed = preview_framing;
  s.set_azimuth_offset(0);
  IFO_TRY(after, s.renderer->render(compared(s.frame), app::written_outputs(s)));
  s.framed = own_framing;
  s.set_azimuth_offset(0);
  IFO_TRY_STATUS(model_.session_started());
  std::string cost;
  // The context image's colour (linear RGBA), then each OPD/dOPD image's.
  if (!after.images.empty() && !before.images.empty() && after.images[0].rgba.size() == before.images[0].rgba.size()) {
    const app::ColourDifference d = app::colour_difference(after.images[0], before.images[0]);
    cost += fmt::format(": {} colour: largest {:.3g}, RMS {:.3g}", after.images[0].instance, d.max, d.rms);
  }
  for (const auto& d : app::opd_differences(after.images, before.images))
    cost += fmt::format("; {} {}: largest {:.3g}, RMS {:.3g} of its largest |value|", d.image, d.channel, d.max_rel, d.rms_rel);
  spdlog::info("refined from level {} to {} ({}x{}x{} voxels) {:.2f} s after the preview; level {} differed from it by{}", level,
               s.level > 0 ? fmt::format("level {}", s.level) : std::string("full resolution"), s.volume->dims[0],
               s.volume->dims[1], s.volume->dims[2], std::chrono::duration<double>(Clock::now() - preview_start_).count(),
               level, cost.empty() ? ": not measured (no image read back)" : cost);
  glfwSetWindowTitle(window_, model_.title().c_str());
  // The next finer level, while full resolution is still loading.
  if (s.level > 1 && full_.valid() && !finer_.valid()) load_level(s.level - 1, finer_, finer_progress_);
  return Ok{};
}

Status Viewer::load_scene_file(const fs::path& file) {
  std::error_code ec;
  if (!fs::is_regular_file(file, ec)) return input_error(fmt::format("{}: no such scene file", file.string()));
  app::RenderOptions r = r_;
  r.scene_file = file.string();
  r.volume_file.clear();
  r.modes.clear();
  // (the image's size, beside the panel)
  const VkRect2D area = image_area();
  r.size = fmt::format("{}x{}", area.extent.width, area.extent.height);
  IFO_TRY_STATUS(load(g_, r));
  model_.set_scene_file(file.string());
  glfwSetWindowTitle(window_, model_.title().c_str());
  spdlog::info("loaded the scene {}", file.string());
  return Ok{};
}

Status Viewer::follow_window() {
  IFO_TRY(changed, presenter_->follow_window());
  extent_ = presenter_->extent();
  layout();
  if (changed) model_.invalidate();
  return Ok{};
}

void Viewer::on_mouse_button(int button, int action, int mods) {
  if (!loaded_) return;
  Button b;
  if (button == GLFW_MOUSE_BUTTON_LEFT) b = Button::Left;
  else if (button == GLFW_MOUSE_BUTTON_RIGHT) b = Button::Right;
  else if (button == GLFW_MOUSE_BUTTON_MIDDLE) b = Button::Middle;
  else return;
  input_.button(b, action == GLFW_PRESS, (mods & GLFW_MOD_SHIFT) != 0, (mods & GLFW_MOD_CONTROL) != 0,
                panel_.covers(input_.x(), int(extent_.width)));
}

void Viewer::on_key(int key, int action, int mods) {
  if (action != GLFW_PRESS) return;
  if (!loaded_) {
    if (key == GLFW_KEY_ESCAPE) quit_ = true;  // (Esc while loading: as closing the window)
    return;
  }
  // (Tab moves between fields while one is edited, and a letter is the field's)
  const bool typing = ImGui::GetIO().WantTextInput;
  if (key == GLFW_KEY_F12) keys_.push_back(Key::Screenshot);
  else if (key == GLFW_KEY_S && (mods & GLFW_MOD_CONTROL)) keys_.push_back(Key::Save);
  else if (key == GLFW_KEY_F9) keys_.push_back((mods & GLFW_MOD_SHIFT) ? Key::RecordWindow : Key::Record);
  else if (key == GLFW_KEY_TAB && !typing) keys_.push_back(Key::Panel);
  else if (key == GLFW_KEY_F1) keys_.push_back(Key::Help);
  else if (key == GLFW_KEY_ESCAPE) keys_.push_back(Key::Quit);
}

Status Viewer::run_keys() {
  while (!keys_.empty()) {
    const Key k = keys_.front();
    keys_.pop_front();
    switch (k) {
      case Key::Screenshot:
        IFO_TRY_STATUS(model_.screenshot(fmt::format("out/view/screenshot-{}.png", ++screenshots_)));
        break;
      case Key::Save:
        IFO_TRY_STATUS(model_.save_scene(model_.scene_file().empty() ? fs::path("out/view/scene.json")
                                                                     : fs::path(model_.scene_file())));
        break;
      case Key::Record:
      case Key::RecordWindow:
        // F9 starts a recording and stops it (Shift: the window with the panel).
        if (presenter_->can_grab())
          IFO_TRY_STATUS(record(recording_ ? std::string() : fmt::format("out/view/recording-{}.mp4", ++recordings_),
                                k == Key::RecordWindow));
        break;
      case Key::Panel:
        panel_.toggle();
        spdlog::debug("keys: Tab: the panel {}", panel_.shown() ? "shown" : "hidden");
        break;
      case Key::Help:
        panel_.toggle_help();
        break;
      case Key::Quit:
        quit_ = true;
        break;
    }
  }
  return Ok{};
}

void Viewer::draw_ui() {
  presenter_->begin_ui();
  const int edits = model_.edits();
  panel_.draw(int(extent_.width), int(extent_.height));
  // A panel widget dragged (an editor's point, a slider) is a continuous edit: once a full frame of
  // it takes more than 95 ms (under 10 frames/s), reduced frames while it changes the scene, refined
  // 0.25 s after it stops, as a camera drag is. An edit whose frames are cheap at full size (a
  // wavelength or a modulation: the rays are cached, only the interference pass runs) stays at full
  // size: a reduced frame would cast every ray again, once at the reduced size and once to refine.
  if (model_.edits() != edits && ImGui::IsAnyItemActive() && ImGui::IsMouseDragging(ImGuiMouseButton_Left) &&
      (model_.low_res_shown() || model_.render_ms() > 95))
    model_.set_interacting(true);
  for (auto& text : model_.take_written()) notices_.add(std::move(text));
  notices_.draw(int(extent_.height));
  ImGui::Render();
}

Status Viewer::write_held(int64_t due) {
  for (; recording_held_.width > 0 && recording_written_ < due; ++recording_written_)
    IFO_TRY_STATUS(recording_->add(recording_held_));
  return Ok{};
}

void Viewer::add_to_recording(io::PngImage shown) {
  // The held image covers every movie frame whose time has come before this one's.
  const double t = std::chrono::duration<double>(Clock::now() - recording_start_).count();
  if (auto st = write_held(int64_t(std::ceil(t * kRecordFps))); !st) {
    // (a window resized while recording: the movie ends with the frames it has)
    spdlog::warn("recording stopped: {}", st.error().message);
    recording_held_ = {};
    if (auto done = record(""); !done) spdlog::error("{}", done.error().message);
    return;
  }
  recording_held_ = std::move(shown);
}

Status Viewer::record(const std::string& mp4, bool window) {
  if (recording_) {
    // The image on screen at the stop, for the time it was shown (one frame at least).
    const double t = std::chrono::duration<double>(Clock::now() - recording_start_).count();
    const Status held = write_held(std::max<int64_t>(recording_written_ + 1, int64_t(std::ceil(t * kRecordFps))));
    recording_held_ = {};
    IFO_TRY_STATUS(held);
    IFO_TRY_STATUS(recording_->finish());
    spdlog::info("recorded {}: {} frames, {:.2f} s at {:g} frames/s", recording_file_, recording_->frames(), t, kRecordFps);
    notices_.add(fmt::format("recorded {} ({} frames, {:.1f} s)", recording_file_, recording_->frames(), t));
    recording_.reset();
    model_.set_full_quality(false);
  }
  if (mp4.empty()) return Ok{};
  std::error_code ec;
  if (fs::path(mp4).has_parent_path()) fs::create_directories(fs::path(mp4).parent_path(), ec);
  const VkRect2D area = image_area();
  const int w = window ? int(extent_.width) : int(area.extent.width), h = window ? int(extent_.height) : int(area.extent.height);
  io::MovieOptions mo;
  mo.fps = kRecordFps;
  IFO_TRY(writer, io::MovieWriter::open(mp4, w, h, mo, model_.session().inputs));
  recording_ = std::move(writer);
  recording_file_ = mp4;
  recording_window_ = window;
  recording_start_ = Clock::now();
  recording_held_ = {};
  recording_written_ = 0;
  // (what is recorded is what a finished picture shows: no reduced drag frames)
  model_.set_full_quality(true);
  model_.invalidate();
  spdlog::info("recording {} to {} ({}x{}, {:g} frames/s by the time each image is shown)",
               window ? "the window" : "the image", mp4, w, h, kRecordFps);
  return Ok{};
}

Status Viewer::present() {
  io::PngImage grabbed;
  const bool grab = !grab_file_.empty() || recording_;
  // (one grab a frame: a recording of the image's area takes that, a window grab the window)
  const bool window_grab = !grab_file_.empty() || recording_window_;
  IFO_TRY(remade, presenter_->present(model_.shown(), image_area(), grab ? &grabbed : nullptr,
                                      window_grab ? Presenter::Grab::Window : Presenter::Grab::Image));
  if (recording_ && grabbed.width > 0) {
    io::PngImage shown = grabbed;
    if (!recording_window_ && window_grab) {
      // (this frame's grab is the window's: the image's area cut from it)
      const VkRect2D a = image_area();
      shown = io::PngImage{int(a.extent.width), int(a.extent.height), std::vector<uint8_t>(size_t(a.extent.width) * a.extent.height * 4)};
      for (int y = 0; y < shown.height && y + a.offset.y < grabbed.height; ++y)
        for (int x = 0; x < shown.width && x + a.offset.x < grabbed.width; ++x)
          for (int c = 0; c < 4; ++c)
            shown.rgba[4 * (size_t(y) * size_t(shown.width) + size_t(x)) + size_t(c)] =
                grabbed.rgba[4 * (size_t(y + a.offset.y) * size_t(grabbed.width) + size_t(x + a.offset.x)) + size_t(c)];
    }
    add_to_recording(std::move(shown));
  }
  if (remade) {
    extent_ = presenter_->extent();
    layout();
    model_.invalidate();
  }
  if (!grab_file_.empty()) {
    const fs::path file = grab_file_;
    grab_file_.clear();
    for (const auto& in : model_.session().inputs)
      if (io::same_file(in, file)) return input_error(fmt::format("{}: is an input of this session", file.string()));
    IFO_TRY_STATUS(io::write_png_rgba8(file, grabbed));
    spdlog::info("window grabbed: {}", file.string());
    notices_.add(fmt::format("window grabbed to {}", file.string()));
  }
  return Ok{};
}

Result<double> Viewer::frame() {
  const auto t0 = Clock::now();
  glfwPollEvents();
  layout();
  draw_ui();
  IFO_TRY_STATUS(model_.compose(true));
  IFO_TRY_STATUS(present());
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

Status Viewer::run() {
  while (!glfwWindowShouldClose(window_) && !quit_) {
    const auto frame_start = Clock::now();
    glfwPollEvents();
    int fw = 0, fh = 0;
    glfwGetFramebufferSize(window_, &fw, &fh);
    if (fw == 0 || fh == 0) {
      glfwWaitEvents();
      continue;
    }
    IFO_TRY_STATUS(follow_window());
    const auto ready = [](std::future<Result<app::Session>>& f) {
      return f.valid() && f.wait_for(std::chrono::seconds(0)) == std::future_status::ready;
    };
    if (ready(full_)) {
      IFO_TRY_STATUS(refine(full_.get()));
    } else if (ready(finer_)) {
      auto level = finer_.get();
      // (shown only while it is finer than what is shown)
      if (!level || level->level < model_.session().level) IFO_TRY_STATUS(refine(std::move(level)));
    }
    // Idle for 0.25 s after a drag: refine to full resolution.
    if (!input_.dragging()) model_.refine_when_idle();
    // Hot reload: look at the shader folder twice a second (an unchanged folder costs a cached frame).
    if (!opt_.shader_dir.empty() && Clock::now() - last_shader_poll_ > std::chrono::milliseconds(500)) {
      last_shader_poll_ = Clock::now();
      model_.invalidate();
    }
    IFO_TRY_STATUS(run_keys());
    if (quit_) break;
    // (the title names the mode shown, which the panel and the script change)
    if (std::string t = model_.title(); t != title_) {
      glfwSetWindowTitle(window_, t.c_str());
      spdlog::debug("window title: {}", t);
      title_ = std::move(t);
    }
    draw_ui();
    const bool rendered = model_.dirty() || !model_.has_frame();
    IFO_TRY_STATUS(model_.compose());
    IFO_TRY_STATUS(present());
    if (rendered) model_.adapt_drag_size(std::chrono::duration<double, std::milli>(Clock::now() - frame_start).count());
    ++frame_count_;
    // The panel's "load", now that the frame is over (the load presents progress frames of its own).
    // A file that cannot be loaded leaves the scene shown, and says why in the panel.
    if (auto file = panel_.take_load_request()) {
      const Status st = load_scene_file(*file);
      if (!st) spdlog::error("{}", st.error().message);
      panel_.set_scene_message(st ? "loaded" : st.error().message);
    }
    // The script advances one command a frame, unless it waits.
    IFO_TRY_STATUS(script_->step());
    // (a screenshot is of the full resolution: a pending one is waited for)
    if (opt_.frames > 0 && frame_count_ >= opt_.frames && !full_.valid()) {
      if (!opt_.screenshot.empty()) IFO_TRY_STATUS(model_.screenshot(opt_.screenshot));
      break;
    }
    if (!model_.dirty() && !model_.interacting() && !script_->active() && (opt_.frames == 0 || full_.valid()))
      glfwWaitEventsTimeout(0.1);  // nothing to do: sleep until input (or the full resolution)
  }
  IFO_TRY_STATUS(record(""));  // (a recording under way is finished)
  // Levels still loading behind the preview are not waited for to the end.
  full_progress_.cancelled = true;
  finer_progress_.cancelled = true;
  return app::check_validation(model_.session());
}

Viewer* g_viewer = nullptr;

}  // namespace

Status cmd_view(const app::GlobalOptions& g, const app::RenderOptions& r, const ViewOptions& v) {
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
  app::RenderOptions ro = r;
  // Without a scene, the bundled specimen with every mode to switch between, each with the default
  // scene's parameters (the multi-wavelength modes need their control points).
  if (ro.scene_file.empty() && ro.modes.empty())
    for (const auto& m : app::bench_choices()["viewer_modes"]) ro.modes.push_back(m.get<std::string>());
  ro.default_params = true;
  int fw = 0, fh = 0;
  glfwGetFramebufferSize(window, &fw, &fh);
  // (the image's area beside the panel, shown at the start: the specimen is framed for its aspect)
  ro.size = fmt::format("{}x{}", std::max(fw - Panel::width_when_shown(fw), 16), std::max(fh, 16));
  if (!v.shader_dir.empty()) {
    std::error_code ec;
    if (!fs::is_directory(v.shader_dir, ec))
      return input_error(fmt::format("--shader-dir {}: not a folder", v.shader_dir));
  }
  // The device first (the window shows the loading), then the session on it.
  app::Session s;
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
  glfwSetKeyCallback(window, [](GLFWwindow*, int key, int, int action, int mods) {
    if (g_viewer) g_viewer->on_key(key, action, mods);
  });
  Status st = viewer.init_display();
  if (st) st = viewer.load(g, ro);
  if (st) st = viewer.run();
  g_viewer = nullptr;
  return st;
}

}  // namespace interfero::ui
