#include <interfero/reference/composite_lenses.hpp>

#include <algorithm>
#include <cmath>

namespace interfero::render {

std::vector<float> composite_lenses(const ModeImage& context, const std::vector<const ModeImage*>& lenses,
                                    const CompositeOptions& o) {
  const int w = context.width, h = context.height;
  std::vector<float> out(size_t(4) * w * h);
  auto normalised = [](const ModeImage& m, size_t i, int c) {
    const double lo = m.display_lo, hi = m.display_hi;
    return float(std::clamp((double(m.rgba[4 * i + c]) - lo) / (hi > lo ? hi - lo : 1.0), 0.0, 1.0));
  };
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const size_t i = size_t(y) * w + x;
      float c[3] = {normalised(context, i, 0), normalised(context, i, 1), normalised(context, i, 2)};
      for (const ModeImage* lens : lenses) {
        const double wgt = lens_weight(lens->region, w, h, x + 0.5, y + 0.5);
        if (wgt <= 0) continue;
        for (int k = 0; k < 3; ++k) c[k] = float((1 - wgt) * c[k] + wgt * normalised(*lens, i, k));
      }
      if (o.outline)
        for (const ModeImage* lens : lenses) {
          const auto& g = lens->region;
          if (g.kind == IFO_REGION_FULL || !(g.x1 > g.x0) || !(g.y1 > g.y0)) continue;
          const double d = std::abs(lens_distance(g, w, h, x + 0.5, y + 0.5));
          if (d < o.outline_px + 0.5) {
            const double a = std::clamp(o.outline_px + 0.5 - d, 0.0, 1.0);
            for (int k = 0; k < 3; ++k) c[k] = float((1 - a) * c[k] + a * o.outline_rgb[k]);
          }
        }
      for (int k = 0; k < 3; ++k) out[4 * i + k] = c[k];
      out[4 * i + 3] = 1.0f;
    }
  return out;
}

}  // namespace interfero::render
