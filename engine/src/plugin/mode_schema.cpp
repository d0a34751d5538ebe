#include <interfero/core/json.hpp>
#include <interfero/plugin/mode_schema.hpp>

#include <fmt/format.h>

#include <cmath>

namespace interfero::plugin {

namespace {

const char* const kTypes[] = {"number", "number_or_auto", "bool", "choice", "length_or_auto", "screen_points", "map", "color"};

// The range of a number whose schema gives none (mode_schema.hpp).
constexpr double kDefaultLimit = 1e30, kDefaultMinPositive = 1e-30;
constexpr double kMaxScreenCoordinate = 10;

bool finite_number(const nlohmann::json& v) { return v.is_number() && std::isfinite(v.get<double>()); }

}  // namespace

Result<ModeSchema> ModeSchema::parse(const char* text, const std::string& mode) {
  ModeSchema s;
  if (!text) return s;
  s.described_ = true;
  auto bad = [&](const std::string& why) { return input_error(fmt::format("mode {}: its parameter schema {}", mode, why)); };
  auto parsed = parse_json(text);
  if (!parsed) return bad("is " + parsed.error().message);
  const nlohmann::json j = std::move(parsed).value();
  if (!j.is_array()) return bad("is not a JSON array");
  for (size_t i = 0; i < j.size(); ++i) {
    const auto& e = j[i];
    if (!e.is_object() || !e.contains("name") || !e["name"].is_string() || !e.contains("type") || !e["type"].is_string())
      return bad(fmt::format("entry {} needs a name and a type", i));
    ParamSchema p;
    p.name = e["name"];
    p.type = e["type"];
    if (std::find(std::begin(kTypes), std::end(kTypes), p.type) == std::end(kTypes))
      return bad(fmt::format("gives {} the unknown type {}", p.name, p.type));
    p.unit = e.value("unit", "");
    p.doc = e.value("doc", "");
    p.label = e.value("label", "");
    if (p.label.empty()) {
      p.label = p.name;
      std::replace(p.label.begin(), p.label.end(), '_', ' ');
    }
    p.default_value = e.value("default", nlohmann::json());
    if (e.contains("range")) {
      const auto& r = e["range"];
      if (!r.is_array() || r.size() != 2 || !finite_number(r[0]) || !finite_number(r[1]))
        return bad(fmt::format("gives {} a range that is not [lo, hi]", p.name));
      p.lo = r[0].get<double>();
      p.hi = r[1].get<double>();
    }
    p.positive = e.value("positive", false);
    if (p.lo && p.hi && !(*p.lo <= *p.hi)) return bad(fmt::format("gives {} a range whose low end is above its high end", p.name));
    if (p.type == "choice") {
      if (!e.contains("choices") || !e["choices"].is_array() || e["choices"].empty())
        return bad(fmt::format("gives the choice {} no choices", p.name));
      for (const auto& c : e["choices"]) p.choices.push_back(c.get<std::string>());
    }
    p.min_points = e.value("min_points", size_t(0));
    p.max_points = e.value("max_points", size_t(64));
    const auto ui = e.value("ui", nlohmann::json::object());
    p.ui_min = ui.value("min", p.lo.value_or(0.0));
    p.ui_max = ui.value("max", p.hi.value_or(std::max(1.0, 2.0 * std::abs(p.default_value.is_number() ? p.default_value.get<double>() : 1.0))));
    p.ui_log = ui.value("log", false);
    // A number the schema gives no range is kept to what the device's float arithmetic can carry
    // (float's largest is 3.4e38; a length of 1e-45 is a denormal and 1 / it infinite): |x| <= 1e30,
    // and >= 1e-30 where it must be positive (lengths). After the slider's bounds, which keep the
    // schema's own.
    if (p.type == "number" || p.type == "number_or_auto" || p.type == "length_or_auto" || p.type == "screen_points" ||
        p.type == "map") {
      const bool positive = p.positive || p.type == "length_or_auto";
      if (!p.lo) p.lo = positive ? kDefaultMinPositive : -kDefaultLimit;
      if (!p.hi) p.hi = kDefaultLimit;
    }
    if (!p.default_value.is_null())
      if (auto why = check(p, p.default_value); !why.empty()) return bad(fmt::format("gives {} a default that is not valid: {}", p.name, why));
    s.params_.push_back(std::move(p));
  }
  return s;
}

const ParamSchema* ModeSchema::find(const std::string& name) const {
  for (const auto& p : params_)
    if (p.name == name) return &p;
  return nullptr;
}

std::string ModeSchema::check(const ParamSchema& p, const nlohmann::json& v) {
  // "[lo, hi] (unit)", "(0, hi]" for a positive number whose range starts at 0 (the bounds in %g:
  // 1e+15 rather than fifteen zeros).
  const bool open_low = p.positive && !(p.lo && *p.lo > 0);
  const std::string range = fmt::format("{}{:g}, {:g}]{}", open_low ? "(" : "[", p.lo.value_or(open_low ? 0.0 : -kDefaultLimit),
                                        p.hi.value_or(kDefaultLimit),
                                        p.unit.empty() ? "" : p.unit == "length" ? " (length units)" : " (" + p.unit + ")");
  auto in_range = [&](double x) -> std::string {
    if ((p.positive && !(x > 0)) || (p.lo && x < *p.lo) || (p.hi && x > *p.hi)) return fmt::format("{} is out of range {}", x, range);
    return "";
  };
  if (p.type == "number") return finite_number(v) ? in_range(v.get<double>()) : "must be a number";
  if (p.type == "number_or_auto") {
    if (v.is_string()) return v.get<std::string>() == "auto" ? "" : "must be a number or \"auto\"";
    return finite_number(v) ? in_range(v.get<double>()) : "must be a number or \"auto\"";
  }
  if (p.type == "bool") return v.is_boolean() ? "" : "must be true or false";
  if (p.type == "choice") {
    if (v.is_string() && std::find(p.choices.begin(), p.choices.end(), v.get<std::string>()) != p.choices.end()) return "";
    std::string all;
    for (const auto& c : p.choices) all += (all.empty() ? "\"" : ", \"") + c + "\"";
    return "must be one of " + all;
  }
  if (p.type == "length_or_auto") {
    if (v.is_string()) return v.get<std::string>() == "auto" ? "" : "must be a positive length or \"auto\"";
    return finite_number(v) && v.get<double>() > 0 ? in_range(v.get<double>())
                                                    : "must be a positive length in " + range + " or \"auto\"";
  }
  if (p.type == "color") {
    if (!v.is_array() || v.size() != 3) return "must be [r, g, b]";
    for (const auto& c : v)
      if (!finite_number(c) || c.get<double>() < 0 || c.get<double>() > 1) return "must be [r, g, b], each in [0, 1]";
    return "";
  }
  if (p.type == "screen_points" || p.type == "map") {
    const size_t width = p.type == "map" ? 2 : 3;
    if (!v.is_array()) return "must be a list of points";
    if (v.size() < std::max<size_t>(p.min_points, 1) || v.size() > p.max_points)
      return fmt::format("needs {} to {} points", std::max<size_t>(p.min_points, 1), p.max_points);
    for (size_t i = 0; i < v.size(); ++i) {
      const auto& q = v[i];
      if (!q.is_array() || q.size() != width) return fmt::format("point {} must be {}", i, width == 2 ? "[v, y]" : "[x, y, value]");
      for (const auto& c : q)
        if (!finite_number(c)) return fmt::format("point {} must hold finite numbers", i);
      // A screen point's x and y are normalised image coordinates (the lenses' range: the image
      // and nine of its sizes around it); a map's v is the normalised data value.
      const double lo = width == 2 ? 0.0 : -kMaxScreenCoordinate, hi = width == 2 ? 1.0 : kMaxScreenCoordinate;
      for (size_t c = 0; c + 1 < width; ++c)
        if (const double x = q[c].get<double>(); x < lo || x > hi)
          return fmt::format("point {}'s {} {} is out of range [{}, {}]", i, width == 2 ? "v" : c == 0 ? "x" : "y", x, lo, hi);
      if (auto why = in_range(q[width - 1].get<double>()); !why.empty()) return fmt::format("point {}'s value {}", i, why);
    }
    return "";
  }
  return "has a type this host does not know";
}

Status ModeSchema::validate(const nlohmann::json& params, const std::string& path) const {
  if (!described_) return Ok{};
  if (!params.is_object()) return input_error(path + ": mode parameters must be a JSON object");
  for (const auto& [key, value] : params.items()) {
    const ParamSchema* p = find(key);
    if (!p) {
      std::string known;
      for (const auto& q : params_) known += (known.empty() ? "" : ", ") + q.name;
      return input_error(fmt::format("{}.{}: unknown parameter ({})", path, key,
                                     known.empty() ? "this mode takes none" : "it takes " + known));
    }
    if (auto why = check(*p, value); !why.empty()) return input_error(fmt::format("{}.{}: {}", path, key, why));
  }
  return Ok{};
}

std::string ModeSchema::help(const std::string& mode) const {
  if (!described_) return fmt::format("  {}: (its parameters are not described)\n", mode);
  if (params_.empty()) return fmt::format("  {}: no parameters\n", mode);
  std::string s = fmt::format("  {}:\n", mode);
  for (const auto& p : params_) {
    std::string extra;
    if (!p.default_value.is_null()) extra += "default " + p.default_value.dump();
    if (p.lo && p.hi)
      extra += fmt::format("{}range {}{:g}, {:g}]", extra.empty() ? "" : "; ", p.positive && *p.lo <= 0 ? "(" : "[", *p.lo, *p.hi);
    s += fmt::format("    {:<22} {:<15} {}{}\n", p.name, p.type + (p.unit.empty() ? "" : " [" + p.unit + "]"), p.doc,
                     extra.empty() ? "" : " (" + extra + ")");
  }
  return s;
}

}  // namespace interfero::plugin
