#include <interfero/core/json.hpp>
#include <interfero/core/parse_number.hpp>
#include <interfero/app/param_overrides.hpp>

#include <interfero/app/session.hpp>

#include <spdlog/spdlog.h>

#include <cmath>
#include <regex>

namespace interfero::app {

namespace {
// A flag's value that is a finite number (positive when asked) or the word auto: as JSON, for the
// mode's schema to check again.
Result<nlohmann::json> number_or_auto(const std::string& text, const char* flag, const char* what, bool positive) {
  if (text == "auto") return nlohmann::json("auto");
  char* end = nullptr;
  const double x = std::strtod(text.c_str(), &end);
  if (end == text.c_str() || *end != '\0' || !std::isfinite(x) || (positive && !(x > 0)))
    return input_error(fmt::format("{} '{}': expected {} or auto", flag, text, what));
  return nlohmann::json(x);
}
}  // namespace

Result<std::vector<ParamOverride>> optics_aliases(const RenderOptions& r) {
  std::vector<ParamOverride> out;
  if (!r.wavelength.empty()) {
    IFO_TRY(v, number_or_auto(r.wavelength, "--wavelength", "a positive length", true));
    out.push_back({"", "wavelength", v, "--wavelength"});
  }
  if (!r.phase.empty()) {
    IFO_TRY(v, number_or_auto(r.phase, "--phase", "a phase in rad", false));
    out.push_back({"", "phase_rad", v, "--phase"});
  }
  if (r.modulation) {
    if (!(*r.modulation >= 0 && *r.modulation <= 1))
      return input_error(fmt::format("--modulation {}: must lie in [0, 1]", *r.modulation));
    out.push_back({"", "modulation", *r.modulation, "--modulation"});
  }
  if (!r.shear.empty()) {
    static const std::regex re(R"(^\s*([-+0-9.eE]+)\s*(,\s*([-+0-9.eE]+)\s*)?$)");
    std::smatch m;
    if (!std::regex_match(r.shear, m, re))
      return input_error(fmt::format("--shear '{}': expected AMOUNT[,ANGLE_DEG], e.g. 0.5,45", r.shear));
    const auto amount = parse_double(m[1].str());
    const auto angle = m[3].matched ? parse_double(m[3].str()) : std::optional<double>(0.0);
    if (!amount || !angle) return input_error(fmt::format("--shear '{}': not a number", r.shear));
    out.push_back({"", "shear_voxels", *amount, "--shear"});
    if (m[3].matched) out.push_back({"", "shear_angle_deg", *angle, "--shear"});
  }
  return out;
}

Result<ParamOverride> parse_param(const std::string& text) {
  const auto dot = text.find('.'), eq = text.find('=');
  if (dot == std::string::npos || eq == std::string::npos || dot == 0 || eq < dot + 2)
    return input_error(fmt::format("--param '{}': expected MODE.KEY=VALUE (render --help lists the modes' parameters)", text));
  ParamOverride o;
  o.mode = text.substr(0, dot);
  o.key = text.substr(dot + 1, eq - dot - 1);
  o.flag = "--param " + text;
  o.lenses = true;
  const std::string value = text.substr(eq + 1);
  auto parsed = parse_json(value);
  o.value = parsed ? std::move(parsed).value() : nlohmann::json(value);  // (a bare word: a string)
  return o;
}

Status apply_overrides(const std::vector<ParamOverride>& overrides, app::Scene& sc, plugin::ModeRegistry& registry) {
  for (const auto& o : overrides) {
    struct Target {
      const std::string& mode;
      nlohmann::json& params;
    };
    std::vector<Target> targets;
    for (auto& m : sc.modes) targets.push_back({m.name, m.params});
    if (o.lenses)
      for (auto& l : sc.lenses) targets.push_back({l.mode, l.params});
    size_t set = 0, named = 0;
    for (auto& t : targets) {
      if (!o.mode.empty() && t.mode != o.mode) continue;
      ++named;
      IFO_TRY(loaded, registry.load(t.mode));
      const auto& schema = loaded->schema();
      const plugin::ParamSchema* p = schema.find(o.key);
      if (!p) {
        if (o.mode.empty()) continue;  // an alias sets only the modes that take it
        std::string known;
        for (const auto& q : schema.params()) known += (known.empty() ? "" : ", ") + q.name;
        return input_error(fmt::format("{}: mode {} has no parameter {} ({})", o.flag, o.mode, o.key,
                                       known.empty() ? "it takes none" : "it takes " + known));
      }
      if (auto why = plugin::ModeSchema::check(*p, o.value); !why.empty())
        return input_error(fmt::format("{}: {} {}", o.flag, o.key, why));
      t.params[o.key] = o.value;
      ++set;
    }
    if (!o.mode.empty() && named == 0) {
      std::string names;
      for (const auto& m : sc.modes) names += (names.empty() ? "" : ", ") + m.name;
      return input_error(fmt::format("{}: this scene has no mode {} (it has {})", o.flag, o.mode, names));
    }
    if (set == 0) spdlog::warn("{}: no mode of this scene takes {}", o.flag, o.key);
  }
  return Ok{};
}

}  // namespace interfero::app
