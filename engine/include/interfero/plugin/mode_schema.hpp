#pragma once
// A mode's parameter schema (mode_abi.h, IfoModeTable::params_schema): what the tools know of a
// mode's parameters without knowing the mode. The command line's --param MODE.KEY=VALUE and its
// aliases, render --help, scene checks and defaults, and the viewer's panel come from it.
//
// A schema is a JSON array of parameters:
//   {"name": "modulation", "label": "modulation", "type": "number", "unit": "", "range": [0, 1],
//    "default": 0.5, "ui": {"min": 0, "max": 1, "log": false}, "doc": "one line"}
// ("label": the name a panel shows, with the unit beside it; default: the name's words)
// types: number (range [lo, hi] inclusive, "positive": true for > 0), bool, choice ("choices"),
//        length_or_auto (a positive length in the volume's unit, or "auto"), number_or_auto (a
//        number in range, or "auto"), screen_points
//        ([[x, y, value], ...], x and y normalised image coordinates; min_points, max_points; the
//        viewer places them with Ctrl+click), map ([[v, y], ...], v ascending in [0, 1]), color ([r, g, b]).
// A number (a number, number_or_auto, length_or_auto, a point's value) whose schema gives no range
// is held to what the device's float arithmetic carries: [-1e30, 1e30], or [1e-30, 1e30] when it
// must be positive (a length_or_auto always); lo and hi are then set. A screen point's x and y lie
// in [-10, 10] (the lenses' range), a map's v in [0, 1]. A value outside is "<v> is out of range
// [lo, hi] (unit)".
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include <interfero/core/error.hpp>

namespace interfero::plugin {

struct ParamSchema {
  std::string name, label, type, unit, doc;  // (label: the name's words when the schema gives none)
  nlohmann::json default_value;
  std::optional<double> lo, hi;
  bool positive = false;
  std::vector<std::string> choices;
  size_t min_points = 0, max_points = 0;
  double ui_min = 0, ui_max = 1;  // the panel's slider
  bool ui_log = false;
};

class ModeSchema {
 public:
  // `text` NULL: the mode does not describe its parameters (described() is false).
  static Result<ModeSchema> parse(const char* text, const std::string& mode);
  bool described() const { return described_; }
  const std::vector<ParamSchema>& params() const { return params_; }
  const ParamSchema* find(const std::string& name) const;
  // Why `value` is not a valid value of `p` ("" when it is).
  static std::string check(const ParamSchema& p, const nlohmann::json& value);
  // Every key of `params` against the schema: unknown keys and bad values, as "<path>.<key>: why".
  Status validate(const nlohmann::json& params, const std::string& path) const;
  // The parameters for render --help: one line each, name, type, unit, default, doc.
  std::string help(const std::string& mode) const;

 private:
  bool described_ = false;
  std::vector<ParamSchema> params_;
};

}  // namespace interfero::plugin
