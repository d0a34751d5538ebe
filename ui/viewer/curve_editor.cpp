#include "curve_editor.hpp"

#include <algorithm>
#include <cmath>

namespace interfero::ui {

bool CurveEditor::draw(const char* id, std::vector<CurvePoint>& points, const std::vector<uint64_t>& histogram,
                       float height, size_t min_points, size_t max_points) {
  const ImVec2 p0 = ImGui::GetCursorScreenPos();
  const float w = std::max(40.0f, ImGui::GetContentRegionAvail().x), h = height;
  ImGui::InvisibleButton(id, ImVec2(w, h), ImGuiButtonFlags_MouseButtonLeft | ImGuiButtonFlags_MouseButtonRight);
  const bool hovered = ImGui::IsItemHovered();
  ImDrawList* dl = ImGui::GetWindowDrawList();
  dl->AddRectFilled(p0, ImVec2(p0.x + w, p0.y + h), IM_COL32(25, 25, 30, 255));
  // The histogram, log-scaled: a specimen's few bright voxels would vanish on a linear scale.
  if (!histogram.empty()) {
    const double top = std::log1p(double(*std::max_element(histogram.begin(), histogram.end())));
    const float bw = w / float(histogram.size());
    for (size_t i = 0; i < histogram.size(); ++i) {
      if (histogram[i] == 0 || top <= 0) continue;
      const float bh = float(std::log1p(double(histogram[i])) / top) * h;
      dl->AddRectFilled(ImVec2(p0.x + float(i) * bw, p0.y + h - bh), ImVec2(p0.x + float(i + 1) * bw, p0.y + h),
                        IM_COL32(80, 80, 90, 255));
    }
  }
  auto to_screen = [&](const CurvePoint& q) {
    return ImVec2(p0.x + float(q.x) * w, p0.y + (1.0f - float(q.y)) * h);
  };
  const ImVec2 m = ImGui::GetIO().MousePos;
  const double mx = std::clamp((m.x - p0.x) / w, 0.0f, 1.0f), my = std::clamp(1.0f - (m.y - p0.y) / h, 0.0f, 1.0f);
  int under = -1;  // the point under the mouse, within 6 pixels
  for (size_t i = 0; i < points.size(); ++i) {
    const ImVec2 s = to_screen(points[i]);
    if (std::hypot(s.x - m.x, s.y - m.y) <= 6.0f) under = int(i);
  }
  bool changed = false;
  if (hovered && ImGui::IsMouseClicked(ImGuiMouseButton_Left)) {
    if (under >= 0) {
      dragging_ = selected_ = under;
    } else if (points.size() < max_points) {
      // A new point between its neighbours, with the colour of the nearer one.
      const auto at = std::lower_bound(points.begin(), points.end(), mx,
                                       [](const CurvePoint& q, double x) { return q.x < x; });
      CurvePoint q{mx, my, at != points.end() ? at->colour : points.empty() ? IM_COL32_WHITE : points.back().colour};
      const long i = at - points.begin();
      points.insert(at, q);
      dragging_ = selected_ = int(i);
      changed = true;
    }
  }
  if (hovered && ImGui::IsMouseClicked(ImGuiMouseButton_Right) && under >= 0 && points.size() > min_points) {
    points.erase(points.begin() + under);
    selected_ = -1;
    dragging_ = -1;
    changed = true;
  }
  if (dragging_ >= 0 && dragging_ < int(points.size())) {
    if (ImGui::IsMouseDown(ImGuiMouseButton_Left)) {
      const size_t i = size_t(dragging_);
      const double lo = i > 0 ? points[i - 1].x : 0.0, hi = i + 1 < points.size() ? points[i + 1].x : 1.0;
      const double nx = std::clamp(mx, lo, hi);
      if (nx != points[i].x || my != points[i].y) {
        points[i].x = nx;
        points[i].y = my;
        changed = true;
      }
    } else {
      dragging_ = -1;
    }
  } else {
    dragging_ = -1;
  }
  // The curve, then the markers (the selected one ringed).
  std::vector<ImVec2> line;
  if (!points.empty()) line.push_back(ImVec2(p0.x, to_screen(points.front()).y));
  for (const auto& q : points) line.push_back(to_screen(q));
  if (!points.empty()) line.push_back(ImVec2(p0.x + w, to_screen(points.back()).y));
  dl->AddPolyline(line.data(), int(line.size()), IM_COL32(230, 230, 230, 255), 0, 1.5f);
  for (size_t i = 0; i < points.size(); ++i) {
    const ImVec2 s = to_screen(points[i]);
    dl->AddCircleFilled(s, 5.0f, points[i].colour | IM_COL32(0, 0, 0, 255));
    dl->AddCircle(s, int(i) == selected_ ? 8.0f : 5.0f, IM_COL32(255, 255, 255, 255), 0, 1.5f);
  }
  if (selected_ >= int(points.size())) selected_ = -1;
  return changed;
}

}  // namespace interfero::ui
