// `bench --levels`: the scene's frame (every mode of it together, as `render` makes it) at each level
// of the volume's pyramid (scene/pyramid.hpp), at the same camera: the frame time, and what the level
// costs against full resolution — the largest and the RMS difference of each OPD/dOPD image, as a
// fraction of the full-resolution image's largest |value|, and the largest and RMS colour
// difference. Every level renders, as `render --level` does, with the full resolution's statistics,
// medium and reference voxel (app::Session::FullResolution) and here with its camera too, so what
// differs is the sampling alone.
#include "commands.hpp"

#include <interfero/scene/pyramid.hpp>
#include <interfero/app/opd_difference.hpp>

#include <nlohmann/json.hpp>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <optional>

namespace interfero::tool {

Status cmd_bench_levels(const GlobalOptions& g, const RenderOptions& r, const BenchOptions& b) {
  if (b.frames < 1 || b.frames > 100000) return input_error("--frames must be 1 to 100000");
  nlohmann::json rows = nlohmann::json::array();
  std::vector<render::ModeImage> reference;
  int levels = 1;
  std::string volume, device;
  std::optional<scene::OrbitFit> framed;
  for (int level = 0; level < levels && level < 6; ++level) {
    RenderOptions rl = r;
    rl.level = level;
    IFO_TRY(s, open_session(g, rl));
    if (level == 0) {
      levels = scene::level_count(s.volume->dims);
      volume = s.volume_label;
      device = s.ctx->device_name();
      framed = s.framed;
    } else {
      // The same camera: full resolution's framing of the occupied extent (a coarse level's cells
      // reach further).
      s.framed = framed;
      s.set_azimuth_offset(0);
    }
    IFO_TRY(frame, s.renderer->render(s.frame, written_outputs(s)));
    IFO_TRY(timing, run_bench_current(s, b, fmt::format("level {}", level)));
    nlohmann::json row = {{"level", level},
                          {"dims", {s.volume->dims[0], s.volume->dims[1], s.volume->dims[2]}},
                          {"median_ms", timing.median_ms},
                          {"p90_ms", timing.p90_ms}};
    if (level == 0) reference = frame.images;
    for (size_t k = 0; k < frame.images.size() && k < reference.size(); ++k) {
      const ColourDifference colour = colour_difference(reference[k], frame.images[k]);
      row["modes"].push_back({{"mode", frame.images[k].instance}, {"colour_max", colour.max}, {"colour_rms", colour.rms}});
    }
    for (const auto& d : opd_differences(reference, frame.images))
      for (auto& m : row["modes"])
        if (m["mode"] == d.image) {
          m[d.channel + "_max_rel"] = d.max_rel;
          m[d.channel + "_rms_rel"] = d.rms_rel;
        }
    rows.push_back(row);
    IFO_TRY_STATUS(check_validation(s));
  }
  if (b.json) {
    std::printf("%s\n", nlohmann::json{{"volume", volume}, {"device", device}, {"levels", rows}}.dump(2).c_str());
    return Ok{};
  }
  std::printf("%s, %d levels (up to 6 shown), %d frames after %d warm-up, device %s\n", volume.c_str(), levels, b.frames,
              b.warmup, device.c_str());
  std::printf("OPD/dOPD error: against level 0, as a fraction of level 0's largest |value|; colour: largest and RMS "
              "difference of the linear RGBA\n");
  std::printf("%-6s %-16s %10s %8s  %s\n", "level", "voxels", "frame ms", "ratio", "per mode: OPD max / rms, colour max / rms");
  const double ms0 = rows.empty() ? 0 : rows[0]["median_ms"].get<double>();
  for (const auto& row : rows) {
    const auto& d = row["dims"];
    std::string modes;
    for (const auto& m : row.value("modes", nlohmann::json::array())) {
      modes += m["mode"].get<std::string>() + " ";
      for (const char* ch : {"opd", "dopd"})
        if (m.contains(std::string(ch) + "_max_rel"))
          modes += fmt::format("{}: {:.2e} / {:.2e}, ", ch, m[std::string(ch) + "_max_rel"].get<double>(),
                               m[std::string(ch) + "_rms_rel"].get<double>());
      modes += fmt::format("colour {:.3f} / {:.4f};  ", m["colour_max"].get<double>(), m["colour_rms"].get<double>());
    }
    std::printf("%-6d %-16s %10.2f %8.3f  %s\n", row["level"].get<int>(),
                fmt::format("{}x{}x{}", d[0].get<int64_t>(), d[1].get<int64_t>(), d[2].get<int64_t>()).c_str(),
                row["median_ms"].get<double>(), ms0 > 0 ? row["median_ms"].get<double>() / ms0 : 0.0, modes.c_str());
  }
  return Ok{};
}

}  // namespace interfero::tool
