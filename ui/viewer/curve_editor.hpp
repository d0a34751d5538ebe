#pragma once
// A canvas of control points over a histogram: the widget under the transfer-function and the
// refractive-index editors. It knows nothing of what the points mean; each editor maps its own
// quantity onto the canvas's unit square (x right, y up, both in [0, 1]).
//
//   drag a point          moves it (x stays between its neighbours, so the order never changes)
//   click empty canvas    adds a point there
//   right-click a point   removes it (never below the minimum count)
//   click a point         selects it (the editor shows its exact values beside the canvas)
#include <cstdint>
#include <vector>

#include <imgui.h>

namespace interfero::ui {

struct CurvePoint {
  double x = 0, y = 0;            // canvas units, [0, 1]
  ImU32 colour = IM_COL32_WHITE;  // the marker's fill
};

class CurveEditor {
 public:
  // Draws the canvas (the window's width, `height` pixels) and applies this frame's mouse input to
  // `points` (sorted by x). `histogram` (counts, left to right) is drawn log-scaled behind the curve.
  // Returns true when a point moved, appeared or went.
  bool draw(const char* id, std::vector<CurvePoint>& points, const std::vector<uint64_t>& histogram, float height,
            size_t min_points, size_t max_points);
  int selected() const { return selected_; }
  bool dragging() const { return dragging_ >= 0; }

 private:
  int dragging_ = -1;
  int selected_ = -1;
};

}  // namespace interfero::ui
