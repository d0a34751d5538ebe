#include <interfero/scene/index_map.hpp>

#include <algorithm>
#include <cmath>

namespace interfero::scene {

Result<IndexMap> IndexMap::create(std::vector<IndexPoint> points) {
  if (points.empty()) return input_error("index map: needs at least one point");
  if (points.size() > size_t(kMaxPoints))
    return input_error(fmt::format("index map: {} points, at most {}", points.size(), kMaxPoints));
  for (size_t i = 0; i < points.size(); ++i) {
    if (!std::isfinite(points[i].t) || !std::isfinite(points[i].f))
      return input_error(fmt::format("index map point {}: must be finite", i));
    if (std::abs(points[i].f) > 10) return input_error(fmt::format("index map point {}: |f| = {} is beyond 10", i, points[i].f));
    if (i > 0 && points[i].t < points[i - 1].t) return input_error(fmt::format("index map point {}: values must not decrease", i));
  }
  IndexMap m;
  m.points_ = std::move(points);
  return m;
}

namespace {
double to_t(double D, const VolumeStats& s) { return s.max > s.min ? (D - s.min) / (s.max - s.min) : 0.0; }
}  // namespace

Result<IndexMap> IndexMap::linear(double delta_n, double lo, double hi, const VolumeStats& stats) {
  if (!std::isfinite(delta_n)) return input_error("index map: delta_n must be finite");
  if (!(hi > lo)) return input_error(fmt::format("index map: hi ({}) must exceed lo ({})", hi, lo));
  return create({{to_t(lo, stats), 0.0}, {to_t(hi, stats), delta_n}});
}

Result<IndexMap> IndexMap::curve(const std::vector<std::pair<double, double>>& pts, const VolumeStats& stats) {
  std::vector<IndexPoint> out;
  for (const auto& [D, f] : pts) out.push_back({to_t(D, stats), f});
  return create(std::move(out));
}

double IndexMap::evaluate(double t) const {
  if (t <= points_.front().t) return points_.front().f;
  if (t >= points_.back().t) return points_.back().f;
  auto it = std::upper_bound(points_.begin(), points_.end(), t, [](double x, const IndexPoint& p) { return x < p.t; });
  const auto& b = *it;
  const auto& a = *(it - 1);
  return b.t > a.t ? a.f + (t - a.t) / (b.t - a.t) * (b.f - a.f) : b.f;
}

std::vector<double> IndexMap::kinks() const {
  std::vector<double> k;
  for (const auto& p : points_) k.push_back(p.t);
  return k;
}

}  // namespace interfero::scene
