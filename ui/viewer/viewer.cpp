// `interfero view`: the loop that ties the viewer's parts together. The presenter shows frames in
// the window, the model (the only code that edits the scene and the renderer) composes them on the
// device, interaction turns the mouse into the model's intents, the panel draws the editors, the
// script drives the model in tests. This file: the window's events and the frame loop
// (viewer_loading.cpp: loading a scene behind a progress bar; viewer_recording.cpp: movies).
#include <interfero/ui/viewer.hpp>

#include "viewer_app.hpp"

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

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

Status Viewer::init_display() {
  IFO_TRY(p, Presenter::create(window_, *model_.session_for_loading().ctx));
  presenter_ = std::move(p);
  extent_ = presenter_->extent();
  model_.set_display_bgra(presenter_->wants_bgra());
  script_ = std::make_unique<Script>(model_, input_, *this);
  if (!opt_.script.empty()) IFO_TRY_STATUS(script_->load(opt_.script));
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

namespace {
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
