#include "panel.hpp"

#include <imgui.h>

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cfloat>
#include <cmath>
#include <cstdio>
#include <map>
#include <optional>

namespace interfero::ui {

using Edit = ViewerModel::Edit;

// Opacity is per voxel length and spans decades (0.002 for a faint medium, 0.7 for a membrane):
// the canvas shows it on a log scale from 1e-4 to 1, and the bottom edge is 0.
namespace {
double opacity_to_y(double a) { return a <= 1e-4 ? 0.0 : std::clamp((std::log10(a) + 4.0) / 4.0, 0.0, 1.0); }
double y_to_opacity(double y) { return y <= 0.01 ? 0.0 : std::pow(10.0, 4.0 * y - 4.0); }
// Where the slider just drawn is, for tests that drag it through the window system: "LABEL left"
// and "LABEL right", its frame's two ends (6 pixels in), and "LABEL" its middle; `x1` is where its
// frame ends (a label beside it is not part of it).
void remember_slider(std::map<std::string, std::array<double, 2>>& places, const std::string& label, double x1) {
  const ImVec2 lo = ImGui::GetItemRectMin(), hi = ImGui::GetItemRectMax();
  const double y = 0.5 * double(lo.y + hi.y);
  places[label] = {0.5 * (double(lo.x) + x1), y};
  places[label + " left"] = {double(lo.x) + 6.0, y};
  places[label + " right"] = {x1 - 6.0, y};
}
ImU32 rgb_colour(const std::array<double, 4>& c) {
  return IM_COL32(int(255 * std::clamp(c[0], 0.0, 1.0)), int(255 * std::clamp(c[1], 0.0, 1.0)),
                  int(255 * std::clamp(c[2], 0.0, 1.0)), 255);
}
}  // namespace

void Panel::edit_transfer_function() {
  auto tf = m_.scene().transfer_function.points();
  std::vector<CurvePoint> pts;
  for (const auto& p : tf) pts.push_back({p.t, opacity_to_y(p.rgba[3]), rgb_colour(p.rgba)});
  const size_t n_before = pts.size();
  bool changed = tf_editor_.draw("tf", pts, m_.histogram(), 110.0f, 2, size_t(scene::TransferFunction::kMaxPoints));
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
        const auto c = m_.scene().transfer_function.evaluate(cp.x);
        q.rgba = {c[0], c[1], c[2], y_to_opacity(cp.y)};
        for (const auto& old : tf)
          if (old.t == cp.x) q.rgba = {old.rgba[0], old.rgba[1], old.rgba[2], y_to_opacity(cp.y)};
        out.push_back(q);
      }
    }
    tf = out;
    if (auto st = m_.set_transfer_function(out); !st) spdlog::error("{}", st.error().message);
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
      if (auto st = m_.set_transfer_function(tf); !st) spdlog::error("{}", st.error().message);
    }
  }
}

void Panel::edit_index_map() {
  // The curve in data units: the linear default becomes its two end points on the first edit (f = 0
  // where the map in use puts it: the medium's level, so the edit alone changes nothing).
  std::vector<std::pair<double, double>> curve = m_.index_curve();
  const double dmin = m_.session().stats.min, dmax = m_.session().stats.max > m_.session().stats.min ? m_.session().stats.max : m_.session().stats.min + 1;
  double fmax = 0;
  for (const auto& [D, f] : curve) fmax = std::max(fmax, std::abs(f));
  if (!index_editor_.dragging() || index_range_ <= 0) index_range_ = std::max(0.01, 1.5 * fmax);
  std::vector<CurvePoint> pts;
  for (const auto& [D, f] : curve)
    pts.push_back({std::clamp((D - dmin) / (dmax - dmin), 0.0, 1.0), std::clamp(f / index_range_, 0.0, 1.0),
                   IM_COL32(120, 200, 255, 255)});
  if (index_editor_.draw("index", pts, m_.histogram(), 90.0f, 2, size_t(scene::IndexMap::kMaxPoints))) {
    std::vector<std::pair<double, double>> out;
    for (const auto& cp : pts) out.emplace_back(dmin + cp.x * (dmax - dmin), cp.y * index_range_);
    if (auto st = m_.set_index_map(out); !st) spdlog::error("{}", st.error().message);
    curve = out;
  }
  ImGui::TextDisabled("f = n - n(medium), 0 to %.3f; 0 adds no optical path", index_range_);
  // Scaling the whole curve: the specimen's index contrast.
  float contrast = float(fmax);
  if (ImGui::DragFloat("max f", &contrast, 0.0005f, 0.0f, 1.0f, "%.4f") && fmax > 0) {
    for (auto& [D, f] : curve) f *= double(contrast) / fmax;
    if (auto st = m_.set_index_map(curve); !st) spdlog::error("{}", st.error().message);
  }
}

// A collapsing panel section, closed at first unless `open` (and as a script opened or closed it).
bool Panel::section(const char* name, bool open) {
  if (open_sections_.erase(name)) ImGui::SetNextItemOpen(true);
  if (closed_sections_.erase(name)) ImGui::SetNextItemOpen(false);
  return ImGui::CollapsingHeader(name, open ? ImGuiTreeNodeFlags_DefaultOpen : 0);
}

bool Panel::button(const char* label) {
  const bool pressed = ImGui::Button(label);
  const ImVec2 lo = ImGui::GetItemRectMin(), hi = ImGui::GetItemRectMax();
  places_[label] = {0.5 * double(lo.x + hi.x), 0.5 * double(lo.y + hi.y)};
  return pressed;
}

bool Panel::slider(const char* label, float* v, float lo, float hi) {
  const bool changed = ImGui::SliderFloat(label, v, lo, hi);
  // (the frame, not the label beside it: CalcItemWidth is the frame's width)
  remember_slider(places_, label,
                  std::min(double(ImGui::GetItemRectMax().x), double(ImGui::GetItemRectMin().x) + double(ImGui::CalcItemWidth())));
  return changed;
}

std::optional<std::array<double, 2>> Panel::place_of(const std::string& label) const {
  // (a script's word: '_' for the label's spaces)
  std::string spaced = label;
  std::replace(spaced.begin(), spaced.end(), '_', ' ');
  auto it = places_.find(label);
  if (it == places_.end()) it = places_.find(spaced);
  if (it == places_.end()) return std::nullopt;
  return it->second;
}

std::optional<std::filesystem::path> Panel::take_load_request() {
  std::optional<std::filesystem::path> r;
  r.swap(load_request_);
  return r;
}

bool Panel::covers(double x, int window_width) const {
  const int w = width(window_width);
  const double x0 = dock_left_ ? 0.0 : double(window_width - w);
  return (show_panel_ && x >= x0 && x < x0 + w) || show_help_ || ImGui::IsAnyItemActive();
}

void Panel::edit_wavelength_points() {
  const nlohmann::json* shown = m_.wavelength_points();
  if (!shown) return;
  nlohmann::json pts = *shown;
  ImGui::TextDisabled("Ctrl+click on the image adds a point; drag a marker to move it");
  bool changed = false;
  for (size_t i = 0; i < pts.size(); ++i) {
    ImGui::PushID(int(i) + 1000);
    float lambda = pts[i][2].get<float>();
    if (ImGui::SliderFloat(fmt::format("point {} ({:.2f}, {:.2f})", i + 1, pts[i][0].get<double>(),
                                       pts[i][1].get<double>()).c_str(),
                           &lambda, 0.01f, 20.0f, "%.3f", ImGuiSliderFlags_Logarithmic)) {
      pts[i][2] = double(lambda);
      changed = true;
    }
    if (pts.size() > 1) {
      ImGui::SameLine();
      if (ImGui::SmallButton("x")) {
        pts.erase(i);
        ImGui::PopID();
        changed = true;
        break;
      }
    }
    ImGui::PopID();
  }
  if (changed) (void)m_.edit([&](app::Scene& sc) { *m_.wavelength_points_in(sc) = pts; }, Edit::Modes);
}

// Each lens's mode, written on the image at the top of its region.
void Panel::draw_lens_labels() {
  ImDrawList* dl = ImGui::GetBackgroundDrawList();
  const double W = m_.image_width(), H = m_.image_height();
  for (const auto& l : m_.scene().lenses) {
    const double cx = l.circle ? l.cx * W : (l.x + 0.5 * l.w) * W, top = l.circle ? (l.cy - l.r) * H : l.y * H;
    const ImVec2 size = ImGui::CalcTextSize(l.mode.c_str());
    const ImVec2 at(float(m_.image_x0() + cx - 0.5 * size.x), float(m_.image_y0() + std::max(0.0, top + 4.0)));
    dl->AddRectFilled(ImVec2(at.x - 3, at.y - 1), ImVec2(at.x + size.x + 3, at.y + size.y + 1), IM_COL32(0, 0, 0, 170), 3.0f);
    dl->AddText(at, IM_COL32(255, 255, 255, 255), l.mode.c_str());
  }
}

// Each control point's marker on the image, with its λ.
void Panel::draw_wavelength_markers() {
  const nlohmann::json* pts = m_.wavelength_points();
  if (!pts) return;
  ImDrawList* dl = ImGui::GetBackgroundDrawList();
  for (size_t i = 0; i < pts->size(); ++i) {
    const ImVec2 p(float(m_.image_x0() + (*pts)[i][0].get<double>() * m_.image_width()),
                   float(m_.image_y0() + (*pts)[i][1].get<double>() * m_.image_height()));
    dl->AddCircle(p, 7.0f, IM_COL32(0, 0, 0, 255), 0, 3.0f);
    dl->AddCircle(p, 7.0f, IM_COL32(255, 255, 255, 255), 0, 1.5f);
    const std::string label = fmt::format("{:.3g}", (*pts)[i][2].get<double>());
    dl->AddText(ImVec2(p.x + 9, p.y - 7), IM_COL32(255, 255, 255, 255), label.c_str());
  }
}

void Panel::scene_file() {
  if (scene_path_[0] == 0) {
    const std::string def = m_.scene_file().empty() ? "out/view/scene.json" : m_.scene_file();
    std::snprintf(scene_path_.data(), scene_path_.size(), "%s", def.c_str());
  }
  ImGui::InputText("file", scene_path_.data(), scene_path_.size());
  if (button("load")) {
    load_request_ = std::filesystem::path(scene_path_.data());
    scene_io_message_ = "loading";
  }
  ImGui::SameLine();
  if (button("save")) {
    const Status st = m_.save_scene(scene_path_.data());
    scene_io_message_ = st ? "saved" : st.error().message;
  }
  if (!scene_io_message_.empty()) ImGui::TextWrapped("%s", scene_io_message_.c_str());
}

// The contrast on screen (and in screenshots): automatic, the mode's own range, or a window.
void Panel::edit_contrast() {
  using C = app::Scene::Contrast;
  const C now = m_.scene().display_contrast;
  const auto& shown = m_.shown_ranges();
  const std::array<float, 2> in_use = shown.empty() ? std::array<float, 2>{0, 1} : shown[0];
  ImGui::TextUnformatted("contrast");
  C want = now;
  if (ImGui::RadioButton("auto", now == C::Auto)) want = C::Auto;
  ImGui::SameLine();
  if (ImGui::RadioButton("mode's range", now == C::Mode)) want = C::Mode;
  ImGui::SameLine();
  if (ImGui::RadioButton("window", now == C::Window)) want = C::Window;
  std::array<double, 2> window = m_.scene().display_window;
  if (want != now && want == C::Window) window = {in_use[0], in_use[1]};  // (from what is shown)
  if (now == C::Window && want == C::Window) {
    float lo = float(window[0]), hi = float(window[1]);
    const float speed = std::max(1e-6f, (hi - lo) / 200.0f);
    ImGui::SetNextItemWidth(-FLT_MIN);
    if (ImGui::DragFloatRange2("##window", &lo, &hi, speed, 0.0f, 0.0f, "%.4g", "%.4g") && hi > lo) window = {lo, hi};
  } else {
    ImGui::TextDisabled(now == C::Auto ? "  P0.1..P99.9 of the luminance: %.4g .. %.4g" : "  %.4g .. %.4g", in_use[0],
                        in_use[1]);
  }
  if (want != now || window != m_.scene().display_window)
    (void)m_.edit(
        [&](app::Scene& sc) {
          sc.display_contrast = want;
          sc.display_window = window;
        },
        Edit::View);
}

void Panel::edit_camera() {
  app::CameraSpec c = m_.scene().camera;
  bool changed = ImGui::Checkbox("orthographic", &c.orthographic);
  const char* views[] = {"+x", "-x", "+y", "-y", "+z", "-z"};
  for (int i = 0; i < 6; ++i) {
    if (i) ImGui::SameLine();
    if (ImGui::Button(views[i])) c.view = views[i], changed = true;
  }
  if (ImGui::Button("reset")) c = app::CameraSpec{}, changed = true;
  ImGui::SameLine();
  ImGui::Text("zoom %.2f, pan %.2f %.2f", c.zoom, c.pan[0], c.pan[1]);
  if (changed) (void)m_.edit([&](app::Scene& sc) { sc.camera = c; }, Edit::View);
}

void Panel::edit_lenses() {
  std::vector<app::LensSpec> lenses = m_.scene().lenses;
  const auto& modes = m_.scene().modes;
  bool changed = false;
  // (first: it stays where it is as lenses are added below it)
  if (button("add a lens")) {
    const app::LensSpec l = m_.new_lens();
    spdlog::info("lens {} added: {} at ({:.3f}, {:.3f}), radius {:.3f}", lenses.size() + 1, l.mode, l.cx, l.cy, l.r);
    lenses.push_back(l);
    changed = true;
  }
  for (size_t i = 0; i < lenses.size(); ++i) {
    auto& l = lenses[i];
    ImGui::PushID(int(i));
    if (ImGui::BeginCombo(fmt::format("lens {} ({})", i + 1, l.circle ? "circle" : "rect").c_str(), l.mode.c_str())) {
      for (const auto& m : modes)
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
    const plugin::ModeSchema* ls = m_.schema_of(l.mode);
    if (ls && !ls->params().empty() && ImGui::TreeNode("parameters")) {
      changed |= edit_mode_params(*ls, l.params, {m_.scalars_of(i + 1), m_.session().volume->unit, &places_});
      ImGui::TreePop();
    }
    if (ImGui::Button("remove")) {
      lenses.erase(lenses.begin() + long(i));
      changed = true;
      ImGui::PopID();
      break;
    }
    ImGui::PopID();
  }
  if (changed) (void)m_.edit([&](app::Scene& sc) { sc.lenses = lenses; }, Edit::Modes);
}

void Panel::edit_slicer() {
  const auto& volume = *m_.session().volume;
  std::optional<scene::SlicerSpec> slicer = m_.scene().slicer;
  bool on = slicer.has_value();
  bool changed = ImGui::Checkbox("slab", &on);
  if (changed) {
    if (on) {
      scene::SlicerSpec sp;
      sp.thickness = 0.25 * volume.extent()[2];
      slicer = sp;
    } else {
      slicer.reset();
    }
  }
  if (slicer) {
    auto& sp = *slicer;
    const float ext = float(std::max({volume.extent()[0], volume.extent()[1], volume.extent()[2]}));
    float centre = float(sp.center), thick = float(sp.thickness);
    float rot[3] = {float(sp.rotation_deg[0]), float(sp.rotation_deg[1]), float(sp.rotation_deg[2])};
    if (slider("centre", &centre, -0.5f * ext, 0.5f * ext)) sp.center = centre, changed = true;
    if (slider("thickness", &thick, 0.5f, ext)) sp.thickness = thick, changed = true;
    if (ImGui::SliderFloat3("rotation", rot, -180.0f, 180.0f)) {
      sp.rotation_deg = {rot[0], rot[1], rot[2]};
      sp.normal.reset();
      changed = true;
    }
    changed |= slicer_view_.draw(sp, volume.extent(), m_.session().frame.camera.forward, volume.unit, 150.0f);
  }
  if (changed) (void)m_.edit([&](app::Scene& sc) { sc.slicer = slicer; }, Edit::Modes);
}

void Panel::draw(int window_width, int window_height) {
  places_.clear();
  draw_lens_labels();
  draw_wavelength_markers();
  if (show_panel_) {
    const int w = width(window_width);
    const double x0 = dock_left_ ? 0.0 : double(window_width - w);
    ImGui::SetNextWindowPos(ImVec2(float(x0), 0.0f), ImGuiCond_Always);
    ImGui::SetNextWindowSize(ImVec2(float(w), float(window_height)), ImGuiCond_Always);
    ImGui::Begin("Interfero", nullptr, ImGuiWindowFlags_NoMove | ImGuiWindowFlags_NoResize);
    ImGui::Text("%dx%d%s: %.1f ms", m_.frame_width(), m_.frame_height(), m_.low_res_shown() ? " (dragging: reduced)" : "",
                m_.render_ms());
    ImGui::TextWrapped("F1 keys, Tab panel, F12 screenshot, F9 record, Ctrl+S save");
    if (ImGui::SmallButton(dock_left_ ? "dock right" : "dock left")) dock_left_ = !dock_left_;
    for (const std::string* e : {&m_.render_error(), &m_.edit_error()}) {
      if (e->empty()) continue;
      ImGui::PushStyleColor(ImGuiCol_Text, ImVec4(1.0f, 0.4f, 0.4f, 1.0f));
      ImGui::TextWrapped("%s", e->c_str());
      ImGui::PopStyleColor();
    }
    if (section("Mode", true)) {
      for (const auto& m : m_.scene().modes)
        if (ImGui::RadioButton(m.name.c_str(), m_.context() == m.name) && m.name != m_.context())
          if (const Status st = m_.set_context(m.name); !st) spdlog::error("{}", st.error().message);
      const plugin::ModeSchema* schema = m_.schema_of(m_.context());
      if (const nlohmann::json* shown = m_.context_params(); shown && schema) {
        nlohmann::json p = *shown;
        if (edit_mode_params(*schema, p, {m_.scalars_of(0), m_.session().volume->unit, &places_}))
          (void)m_.edit([&](app::Scene& sc) { *m_.context_params_in(sc) = p; }, Edit::Modes);
        if (m_.wavelength_points()) edit_wavelength_points();
      }
      edit_contrast();
    }
    if (section("Scene file")) scene_file();
    if (section("Transfer function (DVR)")) edit_transfer_function();
    if (section("Refractive index map")) edit_index_map();
    if (section("Camera", true)) edit_camera();
    if (section("Lenses", true)) edit_lenses();
    if (section("Specimen slicer")) edit_slicer();
    ImGui::End();
  }
  if (show_help_) {
    ImGui::Begin("Keys", &show_help_);
    ImGui::Text("drag: orbit the camera (over a lens: move the lens; over a lambda marker: move it)");
    ImGui::Text("right or middle drag, or Shift+drag: pan   wheel: zoom (over a circular lens: resize it)");
    ImGui::Text("Ctrl+click (multi-wavelength modes): a wavelength control point there");
    ImGui::Text("Tab: hide or show the panel   F12: screenshot (PNG and EXR)   F9: record a movie (again: stop)");
    ImGui::Text("Ctrl+S: save the scene (atomically)   Esc: quit");
    ImGui::End();
  }
}

bool edit_mode_params(const plugin::ModeSchema& schema, nlohmann::json& p, const ParamDisplay& display) {
  bool changed = false;
  for (const auto& q : schema.params()) {
    const std::string unit = q.unit == "length" && !display.length_unit.empty() ? display.length_unit : q.unit;
    const nlohmann::json value = p.contains(q.name) ? p[q.name] : q.default_value;
    // The schema's display name, with the unit, on a line of its own above a full-width widget
    // (beside it, ImGui clipped identifiers to about 14 characters: "amplitude_rati").
    const std::string words = q.label;
    const std::string shown = unit.empty() ? words : words + " (" + unit + ")";
    const std::string id = "##" + q.name;
    const char* label = id.c_str();
    const auto heading = [&] {
      ImGui::TextUnformatted(shown.c_str());
      ImGui::SetNextItemWidth(-FLT_MIN);
    };
    if (q.type == "number" && value.is_number()) {
      float x = value.get<float>();
      heading();
      if (ImGui::SliderFloat(label, &x, float(q.ui_min), float(q.ui_max), "%.3f",
                             q.ui_log ? ImGuiSliderFlags_Logarithmic : 0) &&
          plugin::ModeSchema::check(q, x).empty())
        p[q.name] = x, changed = true;
      // (a full-width slider: its frame is the whole item)
      if (display.places) remember_slider(*display.places, words, double(ImGui::GetItemRectMax().x));
    } else if (q.type == "bool" && value.is_boolean()) {
      bool b = value.get<bool>();
      if (ImGui::Checkbox(shown.c_str(), &b)) p[q.name] = b, changed = true;
    } else if (q.type == "choice" && value.is_string()) {
      const std::string cur = value.get<std::string>();
      heading();
      if (ImGui::BeginCombo(label, cur.c_str())) {
        for (const auto& c : q.choices)
          if (ImGui::Selectable(c.c_str(), c == cur) && c != cur) p[q.name] = c, changed = true;
        ImGui::EndCombo();
      }
    } else if (q.type == "length_or_auto" || q.type == "number_or_auto") {
      bool autol = !value.is_number();
      std::optional<double> in_use;
      if (display.in_use)
        if (const auto it = display.in_use->find(q.name); it != display.in_use->end() && std::isfinite(it->second))
          in_use = it->second;
      const std::string box = fmt::format("automatic {}", words);
      const bool clicked = ImGui::Checkbox(box.c_str(), &autol);
      if (display.places) {
        const ImVec2 lo = ImGui::GetItemRectMin(), hi = ImGui::GetItemRectMax();
        // (the box itself, at the item's left: a frame's height square)
        (*display.places)[box] = {double(lo.x) + 0.5 * double(hi.y - lo.y), 0.5 * double(lo.y + hi.y)};
      }
      if (clicked) {
        // Leaving "auto": the value in use (an angle within the slider's turn), else the schema's
        // default if it is a number, else 1.
        nlohmann::json start = q.default_value.is_number() ? q.default_value : nlohmann::json(1.0);
        if (in_use) {
          double x = *in_use;
          if (q.unit == "rad" && q.ui_max - q.ui_min >= 6.283185307179586 - 1e-6)
            x = q.ui_min + std::fmod(std::fmod(x - q.ui_min, 2 * M_PI) + 2 * M_PI, 2 * M_PI);
          if (plugin::ModeSchema::check(q, x).empty()) start = x;
        }
        p[q.name] = autol ? nlohmann::json("auto") : start;
        if (!autol)
          spdlog::info("{}: taken over from the automatic value {}", q.name,
                       in_use ? fmt::format("in use, {:.9g} (starts at {:.9g})", *in_use, start.get<double>())
                              : fmt::format("(none known; starts at {:.9g})", start.get<double>()));
        changed = true;
      }
      if (autol) {
        // (what the automatic rule chose, on the frame shown)
        const std::string v = in_use ? fmt::format("{:.4g}{}{}", *in_use, unit.empty() ? "" : " ", unit) : "(not known yet)";
        ImGui::TextDisabled("  in use: %s", v.c_str());
      }
      if (!autol && value.is_number()) {
        float x = value.get<float>();
        ImGui::SetNextItemWidth(-FLT_MIN);
        if (ImGui::SliderFloat(label, &x, float(q.ui_min), float(q.ui_max), "%.3f",
                               q.ui_log ? ImGuiSliderFlags_Logarithmic : 0) &&
            plugin::ModeSchema::check(q, x).empty())
          p[q.name] = x, changed = true;
      }
    } else if (q.type == "color" && value.is_array() && value.size() == 3) {
      float c[3] = {value[0].get<float>(), value[1].get<float>(), value[2].get<float>()};
      heading();
      if (ImGui::ColorEdit3(label, c)) p[q.name] = {c[0], c[1], c[2]}, changed = true;
    } else if (q.type == "map") {
      ImGui::TextWrapped("%s: %s", shown.c_str(), value.dump().c_str());
    }
    if (!q.doc.empty() && ImGui::IsItemHovered()) ImGui::SetTooltip("%s", q.doc.c_str());
  }
  return changed;
}

}  // namespace interfero::ui
