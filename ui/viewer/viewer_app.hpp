#pragma once
// The viewer's loop object (viewer.cpp: the window's events and the frame loop; viewer_loading.cpp:
// a scene loaded behind a progress bar and a preview refined; viewer_recording.cpp: timed movies).
// Private to ui/viewer.
#include "interaction.hpp"
#include "notices.hpp"
#include "panel.hpp"
#include "presenter.hpp"
#include "script.hpp"
#include "viewer_model.hpp"

#include <interfero/io/movie.hpp>
#include <interfero/ui/viewer.hpp>

#define GLFW_INCLUDE_VULKAN
#include <GLFW/glfw3.h>

#include <chrono>
#include <deque>
#include <filesystem>
#include <future>
#include <memory>
#include <string>

namespace interfero::ui {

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
  Status load_scene(const std::filesystem::path& file) override { return load_scene_file(file); }
  void resize_window(int width, int height) override { glfwSetWindowSize(window_, width, height); }
  bool can_grab() const override { return presenter_->can_grab(); }
  void grab_next(const std::string& png) override { grab_file_ = png; }
  Status record(const std::string& mp4, bool window = false) override;
  Panel& panel() override { return panel_; }
  void quit() override { quit_ = true; }

 private:
  // Replaces the session with another scene file's (its volume, modes, lenses); the old one stays
  // when the file cannot be loaded.
  Status load_scene_file(const std::filesystem::path& file);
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
  std::chrono::steady_clock::time_point preview_start_;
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
  std::chrono::steady_clock::time_point recording_start_;
  io::PngImage recording_held_;    // the image on screen, not yet written
  int64_t recording_written_ = 0;  // movie frames written
  int recordings_ = 0;
  // The window's own keys, one action per press (GLFW_PRESS: a key held repeats, and is not
  // pressed again).
  enum class Key { Screenshot, Save, Record, RecordWindow, Panel, Help, Quit };
  std::deque<Key> keys_;
  Notices notices_;
  std::string title_;  // the window's, as last set by the loop
  std::chrono::steady_clock::time_point last_shader_poll_ = std::chrono::steady_clock::now();
  int frame_count_ = 0;
  bool quit_ = false;
  int screenshots_ = 0;
};

}  // namespace interfero::ui
