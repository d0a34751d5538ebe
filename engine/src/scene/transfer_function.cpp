#include <interfero/scene/transfer_function.hpp>

#include <algorithm>
#include <cmath>

namespace interfero::scene {

Result<TransferFunction> TransferFunction::create(std::vector<TfPoint> points) {
  if (points.empty()) return input_error("transfer function: needs at least one control point");
  if (points.size() > size_t(kMaxPoints))
    return input_error(fmt::format("transfer function: {} control points, at most {}", points.size(), kMaxPoints));
  for (size_t i = 0; i < points.size(); ++i) {
    const auto& p = points[i];
    if (!std::isfinite(p.t) || p.t < 0 || p.t > 1)
      return input_error(fmt::format("transfer function point {}: t = {} must lie in [0, 1]", i, p.t));
    for (double c : p.rgba)
      if (!std::isfinite(c) || c < 0 || c > 1)
        return input_error(fmt::format("transfer function point {}: colour and opacity must lie in [0, 1]", i));
    if (i > 0 && p.t < points[i - 1].t)
      return input_error(fmt::format("transfer function point {}: t must not decrease", i));
  }
  TransferFunction tf;
  tf.points_ = std::move(points);
  return tf;
}

TransferFunction TransferFunction::default_tf() {
  // Tuned to the bundled cell specimen: medium and noise transparent, cytoplasm a faint haze,
  // chromatin violet, filaments and vesicles green, membranes gold, the nucleolus red.
  return create({{0.00, {0.00, 0.00, 0.00, 0.000}},
                 {0.18, {0.30, 0.40, 0.60, 0.000}},
                 {0.22, {0.30, 0.40, 0.60, 0.002}},
                 {0.45, {0.55, 0.30, 0.85, 0.012}},
                 {0.60, {0.25, 1.00, 0.55, 0.100}},
                 {0.78, {1.00, 0.80, 0.35, 0.060}},
                 {1.00, {1.00, 0.25, 0.20, 0.700}}})
      .take();
}

std::array<double, 4> TransferFunction::evaluate(double t) const {
  if (t <= points_.front().t) return points_.front().rgba;
  if (t >= points_.back().t) return points_.back().rgba;
  auto it = std::upper_bound(points_.begin(), points_.end(), t, [](double x, const TfPoint& p) { return x < p.t; });
  const TfPoint& b = *it;
  const TfPoint& a = *(it - 1);
  const double w = b.t > a.t ? (t - a.t) / (b.t - a.t) : 1.0;
  std::array<double, 4> r;
  for (int c = 0; c < 4; ++c) r[c] = a.rgba[c] + w * (b.rgba[c] - a.rgba[c]);
  return r;
}

}  // namespace interfero::scene
