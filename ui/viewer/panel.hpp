#pragma once
// The viewer's panel (Dear ImGui, docked right or left; Tab hides it): the mode and its parameters,
// generated from the mode's parameter schema (the panel knows no mode), a multi-wavelength mode's
// control points, the scene file, the transfer-function and index-map editors over the data's
// histogram, the camera, the lenses and the specimen slicer; the λ markers on the image and the
// keys' help. Every change goes through the viewer model.
#include <array>
#include <functional>
#include <set>
#include <string>

#include "curve_editor.hpp"
#include "slicer_view.hpp"
#include "viewer_model.hpp"

namespace interfero::ui {

class Panel {
 public:
  // What the panel asks of the viewer that is not the model's: loading another scene file (its
  // volume loads behind the viewer's progress bar).
  using LoadScene = std::function<Status(const std::filesystem::path&)>;
  Panel(ViewerModel& model, LoadScene load) : m_(model), load_(std::move(load)) {}

  // Draws this frame's panel, markers and help (between the presenter's begin_ui and ImGui::Render).
  void draw(int window_width, int window_height);
  // Whether a window pixel's column is the panel's (the pointer there belongs to it).
  bool covers(double x, int window_width) const;
  void show(bool on) { show_panel_ = on; }
  void toggle() { show_panel_ = !show_panel_; }
  void show_help() { show_help_ = true; }
  void dock_left(bool left) { dock_left_ = left; }
  // Opens a section on the next frame (tests and demos: the editors start closed).
  void open(const std::string& section) { open_sections_.insert(section); }
  static constexpr double kWidth = 330;

 private:
  bool section(const char* name);
  void edit_transfer_function();
  void edit_index_map();
  void edit_wavelength_points();
  void draw_wavelength_markers(int window_width, int window_height);
  void edit_camera();
  void edit_lenses();
  void edit_slicer();
  void scene_file();

  ViewerModel& m_;
  LoadScene load_;
  bool show_help_ = false, show_panel_ = true, dock_left_ = false;
  std::set<std::string> open_sections_;
  std::array<char, 1024> scene_path_{};  // the scene file field
  std::string scene_io_message_;
  CurveEditor tf_editor_, index_editor_;
  SlicerView slicer_view_;
  double index_range_ = 0;  // the index editor's vertical range (f), fixed while the user drags
};

// A mode's parameters (the context's or a lens's), one widget each, from the mode's schema. Screen
// points are placed on the image, maps are shown as they are. True when a value changed.
bool edit_mode_params(const plugin::ModeSchema& schema, nlohmann::json& params);

}  // namespace interfero::ui
