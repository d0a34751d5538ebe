#include <interfero/app/phase_check.hpp>

#include <nlohmann/json.hpp>
#include <spdlog/spdlog.h>

#include <atomic>
#include <cmath>

namespace interfero::app {

double max_fringe_order(const render::ModeImage& img) {
  const render::ExtraChannel *value = nullptr, *lambda_field = nullptr;
  for (const auto& e : img.extra) {
    if (e.name == "opd" || e.name == "dopd") value = &e;
    if (e.name == "wavelength") lambda_field = &e;
  }
  if (!value) return 0;
  double lambda = 0;
  if (auto it = img.scalars.find("wavelength"); it != img.scalars.end()) lambda = it->second;
  if (!(lambda > 0)) {
    const auto params = nlohmann::json::parse(img.params_json, nullptr, false);
    if (params.is_object() && params.contains("wavelength") && params["wavelength"].is_number())
      lambda = params["wavelength"].get<double>();
  }
  double worst = 0;
  for (size_t i = 0; i < value->values.size(); ++i) {
    const double d = value->value(i);
    const double l = lambda_field && i < lambda_field->values.size() ? double(lambda_field->values[i]) : lambda;
    if (l > 0) worst = std::max(worst, std::abs(d) / l);
  }
  return worst;
}

void warn_if_phase_lost(const render::ModeImage& img) {
  static std::atomic<bool> warned{false};
  constexpr double kLimit = 4194304.0;  // 2^22
  if (warned.load()) return;
  const double u = max_fringe_order(img);
  if (u > kLimit && !warned.exchange(true))
    spdlog::warn("{}: d / lambda reaches {:.3g}, beyond 2^22: the OPD is good to ~1e-7 of itself, so the fringe phase "
                 "there is uncertain by a fringe or more (a longer wavelength, or a thinner slab, keeps it)",
                 img.instance.empty() ? img.mode : img.instance, u);
}

}  // namespace interfero::app
