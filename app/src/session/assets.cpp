#include <interfero/app/assets.hpp>

#include "embedded_assets.hpp"

namespace interfero::app {

const nlohmann::ordered_json& default_scene_json() {
  static const nlohmann::ordered_json j = nlohmann::ordered_json::parse(embedded_assets::k_default);
  return j;
}

const nlohmann::json& bench_choices() {
  static const nlohmann::json j = nlohmann::json::parse(embedded_assets::k_bench);
  return j;
}

}  // namespace interfero::app
