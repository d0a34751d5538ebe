#include "slicer_view.hpp"

#include <imgui.h>

#include <algorithm>
#include <cmath>

namespace interfero::ui {

void set_slab_planes(scene::SlicerSpec& s, double a, double b, double min_thickness) {
  double lo = std::min(a, b), hi = std::max(a, b);
  if (hi - lo < min_thickness) {
    const double mid = 0.5 * (lo + hi);
    lo = mid - 0.5 * min_thickness;
    hi = mid + 0.5 * min_thickness;
  }
  s.center = 0.5 * (lo + hi);
  s.thickness = hi - lo;
}

bool SlicerView::draw(scene::SlicerSpec& slicer, const std::array<double, 3>& extent, const glm::dvec3& forward,
                      const std::string& unit, float height) {
  const glm::dvec3 n = scene::slicer_normal(slicer);
  // The horizontal axis: the view direction within the slab's plane (any perpendicular when the
  // camera looks along the normal).
  glm::dvec3 u = forward - glm::dot(forward, n) * n;
  if (glm::length(u) < 1e-6) u = std::abs(n.x) < 0.9 ? glm::cross(n, glm::dvec3(1, 0, 0)) : glm::cross(n, glm::dvec3(0, 1, 0));
  u = glm::normalize(u);
  const glm::dvec3 c(extent[0] / 2, extent[1] / 2, extent[2] / 2);
  const double diag = std::sqrt(extent[0] * extent[0] + extent[1] * extent[1] + extent[2] * extent[2]);

  const ImVec2 p0 = ImGui::GetCursorScreenPos();
  const float w = std::max(60.0f, ImGui::GetContentRegionAvail().x), h = height;
  ImGui::InvisibleButton("slicer-view", ImVec2(w, h));
  const bool hovered = ImGui::IsItemHovered();
  ImDrawList* dl = ImGui::GetWindowDrawList();
  dl->PushClipRect(p0, ImVec2(p0.x + w, p0.y + h), true);
  dl->AddRectFilled(p0, ImVec2(p0.x + w, p0.y + h), IM_COL32(20, 22, 28, 255));
  // Pixels per length unit: the box's projection fills the canvas (0.9 of its width, 0.8 of its height).
  double hu = 0, hn = 0;
  for (int k = 0; k < 8; ++k) {
    const glm::dvec3 q = glm::dvec3((k & 1) ? extent[0] : 0, (k & 2) ? extent[1] : 0, (k & 4) ? extent[2] : 0) - c;
    hu = std::max(hu, std::abs(glm::dot(q, u)));
    hn = std::max(hn, std::abs(glm::dot(q, n)));
  }
  const float scale = float(std::min(0.45 * w / std::max(hu, 1e-9), 0.4 * h / std::max(hn, 1e-9)));
  const ImVec2 mid(p0.x + 0.5f * w, p0.y + 0.5f * h);
  auto to_screen = [&](const glm::dvec3& p) {
    const glm::dvec3 q = p - c;
    return ImVec2(mid.x + float(glm::dot(q, u)) * scale, mid.y - float(glm::dot(q, n)) * scale);
  };
  // The slab: a band between its planes, under the box's edges.
  const auto planes = slab_planes(slicer);
  const float y_lo = mid.y - float(planes[0]) * scale, y_hi = mid.y - float(planes[1]) * scale;
  dl->AddRectFilled(ImVec2(p0.x, y_hi), ImVec2(p0.x + w, y_lo), IM_COL32(70, 140, 220, 70));
  // The box's twelve edges.
  for (int e = 0; e < 12; ++e) {
    const int axis = e / 4, a = (axis + 1) % 3, b = (axis + 2) % 3;
    glm::dvec3 p(0), q(0);
    p[a] = q[a] = (e & 1) ? extent[size_t(a)] : 0;
    p[b] = q[b] = (e & 2) ? extent[size_t(b)] : 0;
    q[axis] = extent[size_t(axis)];
    dl->AddLine(to_screen(p), to_screen(q), IM_COL32(200, 200, 200, 255), 1.0f);
  }
  // The calipers: each plane a line with a jaw at the right edge.
  for (int k = 0; k < 2; ++k) {
    const float y = k == 0 ? y_lo : y_hi;
    const ImU32 col = dragging_ == k ? IM_COL32(255, 220, 90, 255) : IM_COL32(110, 180, 255, 255);
    dl->AddLine(ImVec2(p0.x, y), ImVec2(p0.x + w, y), col, 2.0f);
    dl->AddTriangleFilled(ImVec2(p0.x + w - 12, y), ImVec2(p0.x + w, y - (k == 0 ? -7.0f : 7.0f)),
                          ImVec2(p0.x + w, y), col);
  }
  // The camera looks along +u: an arrow at the left edge.
  dl->AddLine(ImVec2(p0.x + 6, mid.y), ImVec2(p0.x + 30, mid.y), IM_COL32(255, 255, 255, 200), 2.0f);
  dl->AddTriangleFilled(ImVec2(p0.x + 30, mid.y - 5), ImVec2(p0.x + 38, mid.y), ImVec2(p0.x + 30, mid.y + 5),
                        IM_COL32(255, 255, 255, 200));
  dl->AddText(ImVec2(p0.x + 6, mid.y + 6), IM_COL32(255, 255, 255, 200), "view");
  dl->PopClipRect();

  // Input: grab the nearer plane within 6 pixels, else the band.
  const ImVec2 m = ImGui::GetIO().MousePos;
  const double along = (mid.y - m.y) / scale;  // the mouse's height along the normal, length units
  bool changed = false;
  if (hovered && ImGui::IsMouseClicked(ImGuiMouseButton_Left)) {
    const float d_lo = std::abs(m.y - y_lo), d_hi = std::abs(m.y - y_hi);
    if (std::min(d_lo, d_hi) <= 6.0f) dragging_ = d_lo <= d_hi ? 0 : 1;
    else if (m.y <= y_lo && m.y >= y_hi) dragging_ = 2;
    grab_ = along;
  }
  if (dragging_ >= 0 && !ImGui::IsMouseDown(ImGuiMouseButton_Left)) dragging_ = -1;
  const double min_thickness = 1e-3 * diag;
  const double limit = 0.5 * diag;
  if (dragging_ >= 0 && along != grab_) {
    const double d = along - grab_;
    grab_ = along;
    auto pl = slab_planes(slicer);
    if (dragging_ == 0) pl[0] = std::clamp(pl[0] + d, -limit, pl[1] - min_thickness);
    else if (dragging_ == 1) pl[1] = std::clamp(pl[1] + d, pl[0] + min_thickness, limit);
    else {
      const double shift = std::clamp(d, -limit - pl[0], limit - pl[1]);
      pl[0] += shift;
      pl[1] += shift;
    }
    set_slab_planes(slicer, pl[0], pl[1], min_thickness);
    changed = true;
  }
  // The readout, and the planes as numbers to type.
  auto pl = slab_planes(slicer);
  float fp[2] = {float(pl[0]), float(pl[1])};
  if (ImGui::DragFloat2(("planes (" + unit + ")").c_str(), fp, float(diag) / 500.0f, float(-limit), float(limit), "%.2f")) {
    set_slab_planes(slicer, fp[0], fp[1], min_thickness);
    changed = true;
  }
  ImGui::Text("thickness %.2f %s, normal (%.2f, %.2f, %.2f)", slicer.thickness, unit.c_str(), n.x, n.y, n.z);
  return changed;
}

}  // namespace interfero::ui
