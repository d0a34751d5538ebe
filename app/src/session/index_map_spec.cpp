// The scene's index map on a volume: its ends from the medium's level or the data's range.
#include <interfero/app/session.hpp>

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>

namespace interfero::app {

namespace {
// A linear map's ends (data units). Without a lo, f = 0 ends at the medium's level (optical path
// differences are relative to it), or at the data's minimum when asked or when the border is no medium.
std::array<double, 2> linear_ends(const app::IndexMapSpec& spec, const app::MediumEstimate& medium,
                                  const scene::VolumeStats& stats) {
  const double lo = spec.lo ? *spec.lo : spec.from == "medium" && medium.usable ? medium.level : stats.min;
  return {lo, spec.hi.value_or(stats.max > stats.min ? stats.max : stats.min + 1)};
}
}  // namespace

std::vector<std::pair<double, double>> index_map_curve(const app::IndexMapSpec& spec,
                                                       const app::MediumEstimate& medium,
                                                       const scene::VolumeStats& stats) {
  if (!spec.points.empty()) return spec.points;
  const auto [lo, hi] = linear_ends(spec, medium, stats);
  return {{lo, 0.0}, {hi, spec.delta_n}};
}

Result<scene::IndexMap> resolve_index_map(const app::IndexMapSpec& spec, const app::MediumEstimate& medium,
                                          const scene::VolumeStats& stats) {
  if (spec.points.empty() && !spec.lo && spec.from == "medium") {
    if (medium.usable)
      spdlog::info("index map: {}", medium.describe());
    else
      spdlog::warn("index map: the volume's border (median {:.6g}) is no medium below the specimen; f = 0 at the "
                   "data's minimum instead",
                   medium.median);
  }
  const auto [lo, hi] = linear_ends(spec, medium, stats);
  auto m = spec.points.empty() ? scene::IndexMap::linear(spec.delta_n, lo, hi, stats)
                               : scene::IndexMap::curve(spec.points, stats);
  if (!m) return input_error("$.index_map: " + m.error().message);
  return m;
}

}  // namespace interfero::app
