#pragma once
// A region (mode_abi.h: normalised image coordinates) in pixels of a width x height image:
// [x0, x1) x [y0, y1), every pixel the region touches (its left and top ends rounded down, its right
// and bottom ends up), clamped to the image. The one rounding both sides of the ABI use: the host
// casts and composites a region's pixels, a mode's own passes address them.
#include <algorithm>
#include <array>
#include <cmath>

#include <interfero/plugin/mode_abi.h>

namespace interfero::mode {

inline std::array<int, 4> region_pixels(const IfoRegion& r, int w, int h) {
  if (r.kind == IFO_REGION_FULL) return {0, 0, w, h};
  auto clampi = [](int v, int lo, int hi) { return std::min(std::max(v, lo), hi); };
  return {clampi(int(std::floor(r.x0 * w)), 0, w), clampi(int(std::floor(r.y0 * h)), 0, h),
          clampi(int(std::ceil(r.x1 * w)), 0, w), clampi(int(std::ceil(r.y1 * h)), 0, h)};
}

}  // namespace interfero::mode
