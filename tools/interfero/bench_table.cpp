#include "bench_table.hpp"

#include <interfero/core/atomic_file.hpp>
#include <interfero/app/assets.hpp>

#include <nlohmann/json.hpp>
#include <spdlog/spdlog.h>

#include <cstdio>
#include <filesystem>

namespace interfero::tool {

namespace fs = std::filesystem;

namespace {



struct Specimen {
  std::string label;
  nlohmann::json volume;
  int frames;  // timed frames (the 2.7 GB tomogram streams its bricks every frame)
};

}  // namespace

Status cmd_bench_table(const GlobalOptions& g, const BenchOptions& b, const std::string& dir, bool only_small) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  std::vector<Specimen> specimens = {
      {"microvilli 1747x1742x221 float32 (2.7 GB)", {{"phantom", "microvilli"}, {"dims", {1747, 1742, 221}}}, 3},
      {"cell 160^3 uint16", {{"phantom", "cell"}, {"size", 160}}, b.frames},
      {"microvilli 512x512x192 float32", {{"phantom", "microvilli"}, {"dims", {512, 512, 192}}}, b.frames}};
  if (only_small) specimens.erase(specimens.begin());
  // The table's modes (assets/bench/bench.json) as the default scene has them.
  nlohmann::ordered_json modes = nlohmann::ordered_json::object();
  for (const auto& name : bench_choices()["table_modes"]) modes[name.get<std::string>()] = default_mode_params()[name.get<std::string>()];
  nlohmann::json out = nlohmann::json::array();
  std::printf("640x480, step 1 voxel, three-quarter view turning 1 degree a frame; median ms (ratio to the first mode)\n");
  std::printf("%-44s", "specimen");
  for (const auto& [name, params] : modes.items()) std::printf(" %16s", name.c_str());
  std::printf("\n");
  for (const auto& sp : specimens) {
    // The table's fixed view (the box's bounding sphere filling the frame), not the default framing
    // of the occupied extent: the same rays in every version compared.
    nlohmann::ordered_json scene = {{"interfero_scene", 1}, {"volume", sp.volume}, {"size", {640, 480}},
                                    {"camera", {{"fit", "box"}}}, {"step_voxels", 1.0}, {"modes", modes}};
    const fs::path file = fs::path(dir) / "table-scene.json";
    IFO_TRY_STATUS(write_file_atomically(file, scene.dump(2)));
    RenderOptions r;
    r.scene_file = file.string();
    spdlog::info("bench --table: {}", sp.label);
    IFO_TRY(s, open_session(g, r));
    BenchOptions bo = b;
    bo.frames = sp.frames;
    bo.warmup = std::min(b.warmup, sp.frames == 3 ? 1 : b.warmup);
    std::vector<double> ms;
    for (const auto& [name, params] : modes.items()) {
      s.renderer->clear_modes();
      IFO_TRY(loaded, s.registry->load(name));
      IFO_TRY_STATUS(s.renderer->add_mode(*loaded, params.dump()));
      IFO_TRY(res, run_bench_current(s, bo, name));
      ms.push_back(res.median_ms);
    }
    std::printf("%-44s", sp.label.c_str());
    nlohmann::json row = {{"specimen", sp.label}};
    size_t i = 0;
    for (const auto& [name, params] : modes.items()) {
      std::printf(" %8.1f (%4.2f)", ms[i], ms[i] / ms[0]);
      row[name] = {{"median_ms", ms[i]}, {"ratio_to_first", ms[i] / ms[0]}};
      ++i;
    }
    std::printf("\n");
    std::fflush(stdout);
    out.push_back(row);
    IFO_TRY_STATUS(check_validation(s));
  }
  if (b.json) std::printf("%s\n", out.dump(2).c_str());
  return Ok{};
}

}  // namespace interfero::tool
