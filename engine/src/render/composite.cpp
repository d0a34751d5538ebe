#include <interfero/render/composite.hpp>

#include <algorithm>
#include <cmath>

namespace interfero::render {

IfoRegion circle_region(double cx, double cy, double r, double feather, int width, int height) {
  // The bounding square in pixels, normalised per axis (a circle stays round in any aspect ratio).
  const double rx = r * height / double(width);
  return {IFO_REGION_CIRCLE, float(cx - rx), float(cy - r), float(cx + rx), float(cy + r), float(feather)};
}

IfoRegion rect_region(double x, double y, double w, double h, double feather) {
  return {IFO_REGION_RECT, float(x), float(y), float(x + w), float(y + h), float(feather)};
}

double lens_distance(const IfoRegion& g, int width, int height, double px, double py) {
  const double x0 = g.x0 * width, x1 = g.x1 * width, y0 = g.y0 * height, y1 = g.y1 * height;
  if (g.kind == IFO_REGION_FULL) return -1e30;
  if (g.kind == IFO_REGION_CIRCLE) {
    const double cx = 0.5 * (x0 + x1), cy = 0.5 * (y0 + y1), r = 0.5 * (y1 - y0);
    return std::hypot(px - cx, py - cy) - r;
  }
  // Rectangle: the usual box distance.
  const double hx = 0.5 * (x1 - x0), hy = 0.5 * (y1 - y0);
  const double qx = std::abs(px - 0.5 * (x0 + x1)) - hx, qy = std::abs(py - 0.5 * (y0 + y1)) - hy;
  return std::hypot(std::max(qx, 0.0), std::max(qy, 0.0)) + std::min(std::max(qx, qy), 0.0);
}

double lens_weight(const IfoRegion& g, int width, int height, double px, double py) {
  if (g.kind == IFO_REGION_FULL) return 1.0;
  if (!(g.x1 > g.x0) || !(g.y1 > g.y0)) return 0.0;  // a lens of zero size shows nothing
  const double d = lens_distance(g, width, height, px, py);
  const double f = g.feather * height;
  if (f <= 0) return d < 0 ? 1.0 : 0.0;
  const double t = std::clamp(-d / f, 0.0, 1.0);  // 0 on the outline, 1 a feather's width inside
  return t * t * (3 - 2 * t);
}

}  // namespace interfero::render
