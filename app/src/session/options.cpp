#include <interfero/app/options.hpp>

#include <interfero/app/assets.hpp>
#include <interfero/app/param_overrides.hpp>
#include <interfero/core/parse_number.hpp>
#include <interfero/io/volume_info.hpp>
#include <interfero/render/composite.hpp>

#include <spdlog/spdlog.h>

#include <cmath>
#include <cstdlib>
#include <regex>

namespace interfero::app {

Result<std::array<int, 2>> parse_size(const std::string& s) {
  static const std::regex re(R"(^(\d{1,5})x(\d{1,5})$)");
  std::smatch m;
  if (!std::regex_match(s, m, re)) return input_error(fmt::format("--size '{}': expected WxH, e.g. 640x480", s));
  const int w = int(*parse_integer(m[1].str())), h = int(*parse_integer(m[2].str()));  // (1 to 5 digits: the regex)
  if (w < 1 || h < 1 || w > 16384 || h > 16384)
    return input_error(fmt::format("--size '{}': each side must be 1 to 16384 pixels", s));
  return std::array<int, 2>{w, h};
}

Result<uint64_t> host_budget_bytes(const RenderOptions& r) {
  // (the default is the readers' own: files above half the physical memory are mapped anyway)
  if (!r.host_memory_mb) return io::VolumeReadOptions::default_map_above();
  if (!(*r.host_memory_mb >= 1 && *r.host_memory_mb <= 1e9))
    return input_error(fmt::format("--host-memory {}: expected a size in MB from 1 to 1e9", *r.host_memory_mb));
  return uint64_t(*r.host_memory_mb * 1e6);
}

Result<int> parse_channel(const std::string& text) {
  if (text.empty()) return -1;
  if (text == "R" || text == "r") return 0;
  if (text == "G" || text == "g") return 1;
  if (text == "B" || text == "b") return 2;
  char* stop = nullptr;
  const long c = std::strtol(text.c_str(), &stop, 10);
  if (*stop != '\0' || c < 0 || c > 63) return input_error(fmt::format("--channel '{}': expected an index from 0 to 63, or R, G, B", text));
  return int(c);
}

Result<std::vector<double>> parse_numbers(const std::string& text, size_t n, const std::string& flag,
                                          const std::string& form) {
  std::vector<double> out;
  size_t start = 0;
  while (start <= text.size()) {
    size_t end = text.find(',', start);
    if (end == std::string::npos) end = text.size();
    const std::string item = text.substr(start, end - start);
    char* stop = nullptr;
    const double v = std::strtod(item.c_str(), &stop);
    if (item.empty() || *stop != '\0' || !std::isfinite(v))
      return input_error(fmt::format("{} '{}': expected {}", flag, text, form));
    out.push_back(v);
    start = end + 1;
  }
  if (out.size() != n) return input_error(fmt::format("{} '{}': expected {}", flag, text, form));
  return out;
}

Status apply_pixel_tools(const RenderOptions& r, app::Scene& sc, int width, int height, plugin::ModeRegistry& registry) {
  if (!r.lenses.empty()) {
    sc.lenses.clear();
    for (const auto& text : r.lenses) {
      const auto c1 = text.find(':'), c2 = c1 == std::string::npos ? c1 : text.find(':', c1 + 1);
      if (c2 == std::string::npos)
        return input_error(fmt::format("--lens '{}': expected MODE:circle:CX,CY,R or MODE:rect:X,Y,W,H (pixels)", text));
      app::LensSpec l;
      l.mode = text.substr(0, c1);
      const std::string shape = text.substr(c1 + 1, c2 - c1 - 1), nums = text.substr(c2 + 1);
      if (shape == "circle") {
        IFO_TRY(v, parse_numbers(nums, 3, "--lens", "MODE:circle:CX,CY,R in pixels"));
        if (v[2] < 0) return input_error(fmt::format("--lens '{}': the radius must not be negative", text));
        l.circle = true;
        l.cx = v[0] / width, l.cy = v[1] / height, l.r = v[2] / height;
      } else if (shape == "rect") {
        IFO_TRY(v, parse_numbers(nums, 4, "--lens", "MODE:rect:X,Y,W,H in pixels"));
        if (v[2] < 0 || v[3] < 0) return input_error(fmt::format("--lens '{}': the size must not be negative", text));
        l.circle = false;
        l.x = v[0] / width, l.y = v[1] / height, l.w = v[2] / width, l.h = v[3] / height;
      } else {
        return input_error(fmt::format("--lens '{}': the shape must be circle or rect", text));
      }
      // A lens mode the scene also names takes the scene's parameters for it.
      for (const auto& m : sc.modes)
        if (m.name == l.mode) l.params = m.params;
      sc.lenses.push_back(std::move(l));
    }
  }
  if (!r.wavelength_points.empty()) {
    nlohmann::json pts = nlohmann::json::array();
    for (const auto& text : r.wavelength_points) {
      IFO_TRY(v, parse_numbers(text, 3, "--wavelength-point", "X,Y,LAMBDA (pixels, length units)"));
      if (!(v[2] > 0)) return input_error(fmt::format("--wavelength-point '{}': lambda must be positive", text));
      pts.push_back({v[0] / width, v[1] / height, v[2]});
    }
    // Every mode (and lens) that takes control points gets them.
    IFO_TRY_STATUS(apply_overrides({{"", "wavelength_points", pts, "--wavelength-point", true}}, sc, registry));
  }
  return Ok{};
}

Status apply_optics_overrides(const RenderOptions& r, app::Scene& sc, plugin::ModeRegistry& registry) {
  if (r.index_contrast) {
    if (!std::isfinite(*r.index_contrast) || std::abs(*r.index_contrast) > 10)
      return input_error("--index-contrast: must be a finite index difference of at most 10");
    sc.index_map.points.clear();
    sc.index_map.delta_n = *r.index_contrast;
  }
  IFO_TRY(overrides, optics_aliases(r));
  for (const auto& text : r.params) {
    IFO_TRY(o, parse_param(text));
    overrides.push_back(std::move(o));
  }
  return apply_overrides(overrides, sc, registry);
}

const nlohmann::ordered_json& default_mode_params() { return default_scene_json()["modes"]; }

}  // namespace interfero::app
