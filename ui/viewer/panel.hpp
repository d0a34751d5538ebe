#pragma once
// The viewer's panel (Dear ImGui, docked right or left; Tab hides it): the mode and its parameters,
// generated from the mode's parameter schema (the panel knows no mode), a multi-wavelength mode's
// control points, the scene file, the transfer-function and index-map editors over the data's
// histogram, the camera, the lenses and the specimen slicer; the λ markers on the image and the
// keys' help. Every change goes through the viewer model.
#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <map>
#include <optional>
#include <set>
#include <string>

#include "curve_editor.hpp"
#include "slicer_view.hpp"
#include "viewer_model.hpp"

namespace interfero::ui {

class Panel {
 public:
  explicit Panel(ViewerModel& model) : m_(model) {}

  // Draws this frame's panel, markers and help (between the presenter's begin_ui and ImGui::Render).
  void draw(int window_width, int window_height);
  // Whether a window pixel's column is the panel's (the pointer there belongs to it).
  bool covers(double x, int window_width) const;
  // The panel's width in a window this wide (0 when hidden): 330 pixels, at most 40 % of the
  // window, so that a small window keeps most of its width for the image.
  int width(int window_width) const { return show_panel_ ? width_when_shown(window_width) : 0; }
  static int width_when_shown(int window_width) { return std::min(kWidth, int(std::lround(0.4 * window_width))); }
  bool docked_left() const { return dock_left_; }
  void show(bool on) { show_panel_ = on; }
  void toggle() { show_panel_ = !show_panel_; }
  bool shown() const { return show_panel_; }
  void toggle_help() { show_help_ = !show_help_; }
  void dock_left(bool left) { dock_left_ = left; }
  // Opens a section on the next frame (tests and demos: the editors start closed).
  void open(const std::string& section) { open_sections_.insert(section); }
  void close(const std::string& section) { closed_sections_.insert(section); }
  // The scene file the user asked to load ("load" in the Scene file section), taken once. The
  // viewer loads it after the frame has ended: a load shows progress frames of its own, and Dear
  // ImGui cannot begin one inside the frame the panel is drawing.
  std::optional<std::filesystem::path> take_load_request();
  // What came of it, shown under the file field.
  void set_scene_message(std::string text) { scene_io_message_ = std::move(text); }
  // The centre of the button labelled `label` as last drawn (window pixels), for tests that click
  // it through the window system; null when it was not drawn.
  std::optional<std::array<double, 2>> place_of(const std::string& label) const;
  static constexpr int kWidth = 330;

 private:
  bool section(const char* name, bool open = false);
  // ImGui::Button that remembers where it was drawn (place_of).
  bool button(const char* label);
  // ImGui::SliderFloat that remembers where its ends were drawn ("LABEL left", "LABEL right").
  bool slider(const char* label, float* v, float lo, float hi);
  void edit_transfer_function();
  void edit_index_map();
  void edit_wavelength_points();
  void draw_wavelength_markers();
  void draw_lens_labels();
  void edit_contrast();
  void edit_camera();
  void edit_lenses();
  void edit_slicer();
  void scene_file();

  ViewerModel& m_;
  std::optional<std::filesystem::path> load_request_;
  std::map<std::string, std::array<double, 2>> places_;
  bool show_help_ = false, show_panel_ = true, dock_left_ = false;
  std::set<std::string> open_sections_, closed_sections_;
  std::array<char, 1024> scene_path_{};  // the scene file field
  std::string scene_io_message_;
  CurveEditor tf_editor_, index_editor_;
  SlicerView slicer_view_;
  double index_range_ = 0;  // the index editor's vertical range (f), fixed while the user drags
};

// What a mode's parameter widgets show beside the parameters: the values in use of its automatic
// parameters (the last frame's scalars of the same name; null when none came back) and the
// volume's length unit (a schema's unit "length").
struct ParamDisplay {
  const std::map<std::string, double>* in_use = nullptr;
  std::string length_unit;
  // Where the "automatic ..." boxes were drawn (window pixels, by their label), for Panel::place_of.
  std::map<std::string, std::array<double, 2>>* places = nullptr;
};

// A mode's parameters (the context's or a lens's), one widget each, from the mode's schema. Screen
// points are placed on the image, maps are shown as they are. An automatic parameter shows the
// value in use, and unticking "automatic" starts from it. True when a value changed.
bool edit_mode_params(const plugin::ModeSchema& schema, nlohmann::json& params, const ParamDisplay& display = {});

}  // namespace interfero::ui
