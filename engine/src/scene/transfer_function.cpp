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
  return create({{0.0, {0.1, 0.2, 1.0, 0.0}}, {0.1, {0.1, 0.2, 1.0, 0.0}}, {1.0, {1.0, 0.9, 0.3, 0.2}}}).take();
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
