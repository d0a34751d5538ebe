#pragma once
// Mouse input to intents on the viewer model: a left drag orbits the camera (over a lens: moves
// the lens; over a λ marker: moves that control point), a right or middle drag (or Shift with the
// left) pans, the wheel zooms (over a circular lens: resizes it), Ctrl+click on a multi-wavelength
// image places a control point. Coordinates are window pixels.
#include "viewer_model.hpp"

namespace interfero::ui {

enum class Button { Left, Right, Middle };

class Interaction {
 public:
  explicit Interaction(ViewerModel& model) : m_(model) {}
  // A press (`pressed`) or release; `over_ui`: the pointer is on the panel (the press is the panel's).
  void button(Button b, bool pressed, bool shift, bool ctrl, bool over_ui);
  void cursor(double x, double y);
  void scroll(double dy, bool over_ui);
  // A drag of (dx, dy) pixels from where the pointer is, as the script's `drag` makes it.
  void drag_by(double dx, double dy);
  bool dragging() const { return dragging_; }
  // Where the pointer was as of the last event handled (a press handled after the moves that
  // followed it, as in a slow frame, would otherwise start its drag at the drag's end).
  double x() const { return x_; }
  double y() const { return y_; }
  // Drags ended, and drags plus placed λ points, delivered by the window system (a script waits for them).
  int drags() const { return drags_; }
  int inputs() const { return inputs_; }

 private:
  ViewerModel& m_;
  bool dragging_ = false, panning_ = false;
  int drag_lens_ = -1, drag_point_ = -1;
  double x_ = 0, y_ = 0;    // the last cursor event's position
  double mx_ = 0, my_ = 0;  // where the drag is
  int drags_ = 0, inputs_ = 0;
};

}  // namespace interfero::ui
