#pragma once
// The fringe filter's per-pixel change of a field as the CPU references compute it (private to
// modes/optics; the held sinc is optics::sinc_held, interference.hpp).
#include <algorithm>
#include <utility>

namespace interfero::optics::detail {

// A field's change per pixel at (x, y) of a w x h image: central differences, one-sided at the edges.
template <class F>
std::pair<double, double> pixel_change(const F& at, int x, int y, int w, int h) {
  const int xl = std::max(x - 1, 0), xr = std::min(x + 1, w - 1), yu = std::max(y - 1, 0), yd = std::min(y + 1, h - 1);
  return {xr > xl ? (at(xr, y) - at(xl, y)) / (xr - xl) : 0.0, yd > yu ? (at(x, yd) - at(x, yu)) / (yd - yu) : 0.0};
}

}  // namespace interfero::optics::detail
