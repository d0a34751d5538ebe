#include "interaction.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>

namespace interfero::ui {

using Edit = ViewerModel::Edit;

void Interaction::button(Button b, bool pressed, bool shift, bool ctrl, bool over_ui) {
  if (pressed) {
    mx_ = x_;
    my_ = y_;
    spdlog::debug("mouse press {} at {:.0f},{:.0f}", int(b), mx_, my_);
    if (over_ui || dragging_) return;
    const auto [u, v] = m_.to_image(mx_, my_);
    // Ctrl+click on a multi-wavelength image places a control point there.
    if (b == Button::Left && ctrl && m_.wavelength_points()) {
      if (const Status st = m_.add_wavelength_point(u, v); !st) spdlog::error("{}", st.error().message);
      ++inputs_;
      return;
    }
    dragging_ = true;
    panning_ = b != Button::Left || shift;
    drag_point_ = panning_ ? -1 : m_.wavelength_point_at(mx_, my_);
    drag_lens_ = panning_ || drag_point_ >= 0 ? -1 : m_.lens_at(mx_, my_);
  } else if (dragging_) {
    dragging_ = false;
    panning_ = false;
    drag_point_ = -1;
    ++drags_;
    ++inputs_;
  }
}

void Interaction::cursor(double x, double y) {
  x_ = x;
  y_ = y;
  if (!dragging_) return;
  const double dx = x - mx_, dy = y - my_;
  mx_ = x;
  my_ = y;
  if (dx == 0 && dy == 0) return;
  m_.set_interacting(true);
  const double W = std::max(1, m_.image_width()), H = std::max(1, m_.image_height());
  if (panning_) {
    // The specimen follows the mouse: pan is in image heights, the image fills the window.
    m_.pan(dx / H, dy / H);
    return;
  }
  if (drag_point_ >= 0) {
    // Only the interference pass runs again: the rays are cached.
    const int i = drag_point_;
    (void)m_.edit(
        [&](app::Scene& sc) {
          nlohmann::json* pts = m_.wavelength_points_in(sc);
          if (!pts || i >= int(pts->size())) return;
          auto& q = (*pts)[size_t(i)];
          q[0] = std::clamp(q[0].get<double>() + dx / W, 0.0, 1.0);
          q[1] = std::clamp(q[1].get<double>() + dy / H, 0.0, 1.0);
        },
        Edit::Modes);
    return;
  }
  if (drag_lens_ >= 0) {
    // Dragging a lens moves it (normalised coordinates, so it keeps its place on a resize).
    const size_t i = size_t(drag_lens_);
    (void)m_.edit(
        [&](app::Scene& sc) {
          auto& l = sc.lenses[i];
          if (l.circle) {
            l.cx = std::clamp(l.cx + dx / W, 0.0, 1.0);
            l.cy = std::clamp(l.cy + dy / H, 0.0, 1.0);
          } else {
            l.x = std::clamp(l.x + dx / W, 0.0, 1.0 - l.w);
            l.y = std::clamp(l.y + dy / H, 0.0, 1.0 - l.h);
          }
        },
        Edit::Modes);
    return;
  }
  m_.orbit(-0.4 * dx, 0.4 * dy);  // 0.4 degree a pixel
}

void Interaction::scroll(double dy, bool over_ui) {
  if (over_ui) return;
  const int lens = m_.lens_at(x_, y_);
  const double f = dy > 0 ? 1.1 : 1 / 1.1;
  if (lens >= 0 && m_.scene().lenses[size_t(lens)].circle) {
    // The wheel over a lens resizes it.
    (void)m_.edit([&](app::Scene& sc) { sc.lenses[size_t(lens)].r = std::clamp(sc.lenses[size_t(lens)].r * f, 0.01, 0.5); },
                  Edit::Modes);
    return;
  }
  m_.zoom(f);  // a magnification, for every projection
}

void Interaction::drag_by(double dx, double dy) {
  dragging_ = true;
  panning_ = false;
  drag_lens_ = -1;
  drag_point_ = -1;
  mx_ = x_;
  my_ = y_;
  cursor(x_ + dx, y_ + dy);
  dragging_ = false;
}

}  // namespace interfero::ui
