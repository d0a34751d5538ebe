#include <interfero/app/opd_difference.hpp>

#include <algorithm>
#include <cmath>

namespace interfero::app {

std::vector<ChannelDifference> opd_differences(const std::vector<render::ModeImage>& reference,
                                               const std::vector<render::ModeImage>& other) {
  std::vector<ChannelDifference> out;
  for (size_t k = 0; k < reference.size() && k < other.size(); ++k) {
    const auto& a = reference[k];
    const auto& b = other[k];
    if (a.instance != b.instance || a.width != b.width || a.height != b.height) continue;
    for (const auto& ca : a.extra) {
      if (ca.name != "opd" && ca.name != "dopd") continue;
      auto cb = std::find_if(b.extra.begin(), b.extra.end(), [&](const render::ExtraChannel& c) { return c.name == ca.name; });
      if (cb == b.extra.end() || cb->values.size() != ca.values.size() || ca.values.empty()) continue;
      double peak = 0, worst = 0, sum2 = 0;
      for (size_t i = 0; i < ca.values.size(); ++i) {
        const double d = cb->value(i) - ca.value(i);
        peak = std::max(peak, std::fabs(ca.value(i)));
        worst = std::max(worst, std::fabs(d));
        sum2 += d * d;
      }
      if (peak > 0) out.push_back({a.instance, ca.name, worst / peak, std::sqrt(sum2 / double(ca.values.size())) / peak});
    }
  }
  return out;
}

ColourDifference colour_difference(const render::ModeImage& reference, const render::ModeImage& other) {
  const auto& a = reference.rgba;
  const auto& b = other.rgba;
  if (a.empty() || a.size() != b.size()) return {};
  double worst = 0, sum2 = 0;
  for (size_t i = 0; i < a.size(); ++i) {
    const double d = std::fabs(double(a[i]) - double(b[i]));
    worst = std::max(worst, d);
    sum2 += d * d;
  }
  return {worst, std::sqrt(sum2 / double(a.size()))};
}

}  // namespace interfero::app
