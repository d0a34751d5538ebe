#pragma once
// Mode parameters from the command line, by the modes' own schemas (plugin/mode_schema.hpp):
// --param MODE.KEY=VALUE sets one mode's parameter, and the optics options (--wavelength, --phase,
// --modulation, --shear, --wavelength-point) are aliases that set their key on every mode whose
// schema has it. No mode is known here by name.
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include <interfero/core/error.hpp>
#include <interfero/plugin/mode_registry.hpp>
#include <interfero/app/scene_file.hpp>

namespace interfero::app {

struct RenderOptions;

struct ParamOverride {
  std::string mode;  // empty: every mode whose schema has `key`
  std::string key;
  nlohmann::json value;
  std::string flag;  // what the user typed, for messages
  bool lenses = false;  // also the lenses' parameters
};

// --wavelength, --phase, --modulation, --shear as overrides of every mode that takes them.
Result<std::vector<ParamOverride>> optics_aliases(const RenderOptions& r);
// "MODE.KEY=VALUE": VALUE is JSON when it parses as JSON, else a string.
Result<ParamOverride> parse_param(const std::string& text);
// Sets each override on the scene's modes (and lenses), checked against the modes' schemas.
Status apply_overrides(const std::vector<ParamOverride>& overrides, app::Scene& sc, plugin::ModeRegistry& registry);

}  // namespace interfero::app
