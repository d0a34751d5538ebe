#pragma once
// The data the tools read instead of naming modes: assets/scenes/default.json (the bundled default
// scene: its modes and their parameters) and assets/bench/bench.json (what bench, its table and
// sweep and the viewer's default set choose), embedded into the binary at build time.
#include <nlohmann/json.hpp>

namespace interfero::app {

const nlohmann::ordered_json& default_scene_json();
const nlohmann::json& bench_choices();

}  // namespace interfero::app
