// Issue 31, items 10 and 11: numbers that would overflow the device's float arithmetic are refused
// naming the key and the range (schema, scene file, command line), every value at a range's end
// renders finite pixels, and the camera has one check for the scene file and the Python dict.
#include "../render_helpers.hpp"
#include "../test_support.hpp"

#include <interfero/plugin/mode_schema.hpp>
#include <interfero/app/phantom.hpp>
#include <interfero/app/scene_file.hpp>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include <sys/wait.h>

using namespace interfero;
namespace fs = std::filesystem;

namespace {

std::string schema_error(const std::string& mode, const std::string& params) {
  auto loaded = test::test_registry().load(mode);
  REQUIRE(loaded.ok());
  auto st = loaded.value()->schema().validate(nlohmann::json::parse(params), "$.modes." + mode);
  REQUIRE_FALSE(st.ok());
  return st.error().message;
}

struct Run {
  int code = -1;
  std::string err;
};

Run run_cli(const std::string& args, const std::string& name) {
  const fs::path dir = test::scratch_dir("values_" + name);
  const std::string cmd = fmt::format("{} {} --out {} >/dev/null 2>{}", INTERFERO_BIN, args, (dir / "out").string(),
                                      (dir / "stderr").string());
  const int status = std::system(cmd.c_str());
  std::ifstream f(dir / "stderr");
  std::stringstream ss;
  ss << f.rdbuf();
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, ss.str()};
}

int error_lines(const std::string& s) {
  std::istringstream in(s);
  int n = 0;
  for (std::string line; std::getline(in, line);) n += line.rfind("error: ", 0) == 0;
  return n;
}

}  // namespace

TEST_CASE("faults: a mode's numbers beyond float's reach are refused naming the key and the range", "[faults][plugin]") {
  // The issue's three: each rendered 75 % NaN pixels with exit 0.
  CHECK(schema_error("pcvr", R"({"wavelength": 1e39})") ==
        "$.modes.pcvr.wavelength: 1e+39 is out of range [1e-20, 1e+20] (length units)");
  CHECK(schema_error("pcvr", R"({"wavelength": 1e-45})") ==
        "$.modes.pcvr.wavelength: 1e-45 is out of range [1e-20, 1e+20] (length units)");
  CHECK(schema_error("pcvr", R"({"phase_rad": 1e39})") == "$.modes.pcvr.phase_rad: 1e+39 is out of range [-1e+06, 1e+06] (rad)");
  CHECK(schema_error("pcvr", R"({"bias_retardation": -1e16})") ==
        "$.modes.pcvr.bias_retardation: -1e+16 is out of range [-1e+15, 1e+15] (length units)");
  CHECK(schema_error("pcvr", R"({"spectrum": "D65", "nm_per_unit": 1e21})") ==
        "$.modes.pcvr.nm_per_unit: 1e+21 is out of range [1e-20, 1e+20] (nm)");
  CHECK(schema_error("dicvr", R"({"shear_angle_deg": 1e7})") ==
        "$.modes.dicvr.shear_angle_deg: 10000000 is out of range [-36000, 36000] (deg)");
  CHECK_THAT(schema_error("pcvr-mw", R"({"wavelength_points": [[0.5, 0.5, 1e39]]})"),
             Catch::Contains("wavelength_points: point 0's value 1e+39 is out of range [1e-20, 1e+20]"));
  CHECK_THAT(schema_error("pcvr-mw", R"({"wavelength_points": [[1e30, 0.5, 1]]})"),
             Catch::Contains("wavelength_points: point 0's x 1e+30 is out of range [-10, 10]"));

  // Every number of every built-in mode has a finite range the schema states.
  for (const char* mode : {"dvr", "pcvr", "pcvr-mw", "dicvr", "dicvr-mw"}) {
    auto loaded = test::test_registry().load(mode);
    REQUIRE(loaded.ok());
    for (const auto& p : loaded.value()->schema().params()) {
      if (p.type == "bool" || p.type == "choice" || p.type == "color") continue;
      INFO(mode << "." << p.name);
      REQUIRE(p.lo.has_value());
      REQUIRE(p.hi.has_value());
      CHECK(std::abs(*p.lo) <= 1e30);
      CHECK(std::abs(*p.hi) <= 1e30);
    }
  }
}

TEST_CASE("faults: a schema number given no range is kept to |x| <= 1e30, a positive one to >= 1e-30", "[faults][plugin]") {
  auto s = plugin::ModeSchema::parse(R"([{"name": "gain", "type": "number"}, {"name": "pitch", "type": "length_or_auto"},
                                         {"name": "width", "type": "number", "positive": true, "unit": "length"}])",
                                     "m");
  REQUIRE(s.ok());
  CHECK(plugin::ModeSchema::check(*s->find("gain"), 1e31) == "1e+31 is out of range [-1e+30, 1e+30]");
  CHECK(plugin::ModeSchema::check(*s->find("gain"), -1e30).empty());
  CHECK(plugin::ModeSchema::check(*s->find("pitch"), 1e-31) == "1e-31 is out of range [1e-30, 1e+30]");
  CHECK(plugin::ModeSchema::check(*s->find("pitch"), "auto").empty());
  CHECK(plugin::ModeSchema::check(*s->find("width"), 0.0) == "0 is out of range [1e-30, 1e+30] (length units)");
  // A schema whose range is upside down is the mode's bug, refused when it loads.
  CHECK_THAT(plugin::ModeSchema::parse(R"([{"name": "x", "type": "number", "range": [1, 0]}])", "m").error().message,
             Catch::Contains("gives x a range whose low end is above its high end"));
}

TEST_CASE("faults: every interference parameter at its range's ends renders finite pixels", "[faults][gpu]") {
  // The demanding case for u = d / lambda: long voxels (1e6 length units) and the index map's
  // largest |f| (10), so the OPD reaches ~1e8 length units.
  auto v = app::make_phantom("cell", 24).take();
  v.spacing = {1e6, 1e6, 1e6};
  auto c = test::make_case(std::move(v), 32, 24, 10.0);
  const std::pair<const char*, const char*> cases[] = {
      {"pcvr", R"({"wavelength": 1e-20, "modulation": 1})"},
      {"pcvr", R"({"wavelength": 1e20, "modulation": 1})"},
      {"pcvr", R"({"wavelength": 1e-20, "modulation": 1, "fringe_filter": true, "fringe_footprint_px": 16})"},
      {"pcvr", R"({"wavelength": 1, "phase_rad": 1e6})"},
      {"pcvr", R"({"wavelength": 1, "phase_rad": -1e6})"},
      {"pcvr", R"({"wavelength": 1e-20, "bias_retardation": 1e15})"},
      {"pcvr", R"({"wavelength": 1e-20, "bias_retardation": -1e15})"},
      {"pcvr", R"({"spectrum": "D65", "nm_per_unit": 1e20, "bias_retardation": 1e15})"},
      {"pcvr", R"({"spectrum": "A", "nm_per_unit": 1e-20, "crossed_polars": true})"},
      {"pcvr-mw", R"({"wavelength_points": [[-10, -10, 1e-20], [10, 10, 1e20]], "modulation": 1})"},
      {"pcvr-mw", R"({"wavelength_points": [[10, -10, 1e-20]], "modulation": 1})"},
      {"dicvr", R"({"wavelength": 1e-20, "shear_voxels": 1e4, "shear_angle_deg": 36000, "modulation": 1})"},
      {"dicvr", R"({"wavelength": 1e20, "shear_voxels": -1e4, "shear_angle_deg": -36000})"},
  };
  for (const auto& [mode, params] : cases) {
    INFO(mode << " " << params);
    // (the values are the schema's own: the host would let them through)
    auto loaded = test::test_registry().load(mode);
    REQUIRE(loaded.ok());
    REQUIRE(loaded.value()->schema().validate(nlohmann::json::parse(params), "$").ok());
    const auto img = test::render_one(c, mode, params);
    size_t nonfinite = 0;
    for (float x : img.rgba) nonfinite += !std::isfinite(x);
    for (const auto& e : img.extra)
      for (size_t i = 0; i < e.values.size(); ++i) nonfinite += !std::isfinite(e.value(i));
    CHECK(nonfinite == 0);
  }
  REQUIRE_VALIDATION_CLEAN();
}

TEST_CASE("faults: the scene's index map keeps its data values and f within float's reach", "[faults][scene]") {
  auto err = [](const std::string& im) {
    auto r = app::parse_scene(R"({"interfero_scene": 1, "index_map": )" + im + "}", ".");
    REQUIRE_FALSE(r.ok());
    return r.error().message;
  };
  CHECK(err(R"({"lo": -1e300, "hi": 1})") == "$.index_map.lo: -1e+300 is out of range [-1e+30, 1e+30]");
  CHECK(err(R"({"hi": 1e31})") == "$.index_map.hi: 1e+31 is out of range [-1e+30, 1e+30]");
  CHECK(err(R"({"points": [[0, 0], [1e39, 0.1]]})") == "$.index_map.points[1][0]: 1e+39 is out of range [-1e+30, 1e+30]");
  CHECK(err(R"({"points": [[0, 0], [1, 11]]})") ==
        "$.index_map.points[1][1]: 11 is out of range [-10, 10] (the index difference f)");
  CHECK(app::parse_scene(R"({"interfero_scene": 1, "index_map": {"points": [[-1e30, 0], [1e30, -10]]}})", ".").ok());
}

TEST_CASE("faults: the command line refuses overflowing values with one error line and exit 1", "[faults][cli]") {
  const std::pair<const char*, const char*> cases[] = {
      {"--mode pcvr --param pcvr.wavelength=1e39", "wavelength 1e+39 is out of range [1e-20, 1e+20]"},
      {"--mode pcvr --param pcvr.wavelength=1e-45", "wavelength 1e-45 is out of range [1e-20, 1e+20]"},
      {"--mode pcvr --param pcvr.phase_rad=1e39", "phase_rad 1e+39 is out of range [-1e+06, 1e+06]"},
      {"--mode pcvr --wavelength 1e39", "wavelength 1e+39 is out of range [1e-20, 1e+20]"},
  };
  int k = 0;
  for (const auto& [args, why] : cases) {
    const Run r = run_cli(fmt::format("render --size 32x24 {}", args), fmt::format("cli{}", k++));
    INFO(args << "\nstderr: " << r.err);
    CHECK(r.code == 1);
    CHECK(error_lines(r.err) == 1);
    CHECK_THAT(r.err, Catch::Contains(why));
  }
  // The same value in a scene file: the key's JSON path.
  const fs::path dir = test::scratch_dir("values_scene");
  std::ofstream(dir / "s.json") << R"({"interfero_scene": 1, "volume": {"phantom": "cell", "size": 24},
                                       "modes": {"pcvr": {"wavelength": 1e39}}})";
  const Run r = run_cli(fmt::format("render {} --size 32x24", (dir / "s.json").string()), "scene_file");
  INFO(r.err);
  CHECK(r.code == 1);
  CHECK(error_lines(r.err) == 1);
  CHECK_THAT(r.err, Catch::Contains("$.modes.pcvr.wavelength: 1e+39 is out of range [1e-20, 1e+20]"));
}

TEST_CASE("faults: one camera check for the scene file and the Python camera dict", "[faults][scene]") {
  // The Python module merges its dict over the camera as it is, through app::parse_camera; the
  // scene file's "camera" goes through the same function over the defaults.
  app::CameraSpec base;
  base.azimuth_deg = 10;
  const std::pair<const char*, const char*> bad[] = {
      {R"({"fov_deg": 0})", "camera.fov_deg: 0 is out of range [0.01, "},
      {R"({"fov_deg": -10})", "camera.fov_deg: -10 is out of range [0.01, "},
      {R"({"fov_deg": 1000})", "camera.fov_deg: 1000 is out of range [0.01, "},
      {R"({"fov_deg": 170})", "camera.fov_deg: 170 is out of range [0.01, "},
      {R"({"projection": "ortho"})", "camera.projection: 'ortho' is neither \"perspective\" nor \"orthographic\""},
      {R"({"elevation_deg": 91})", "camera.elevation_deg: 91 is out of range [-90, 90]"},
      {R"({"azimuth_deg": "east"})", "camera.azimuth_deg: must be a number"},
      {R"({"roll_deg": 3})", "camera.roll_deg: unknown key"},
  };
  for (const auto& [j, why] : bad) {
    INFO(j);
    auto dict = app::parse_camera(nlohmann::json::parse(j), base, "camera");
    REQUIRE_FALSE(dict.ok());
    CHECK_THAT(dict.error().message, Catch::StartsWith(why));
    // The scene file: the same message under its own path.
    auto file = app::parse_scene(std::string(R"({"interfero_scene": 1, "camera": )") + j + "}", ".");
    REQUIRE_FALSE(file.ok());
    CHECK(file.error().message == "$." + dict.error().message);
  }
  // What the dict does not give stays as it was.
  auto ok = app::parse_camera(nlohmann::json::parse(R"({"fov_deg": 50, "projection": "orthographic"})"), base, "camera");
  REQUIRE(ok.ok());
  CHECK(ok->fov_deg == 50);
  CHECK(ok->orthographic);
  CHECK(ok->azimuth_deg == 10);
  CHECK(ok->elevation_deg == base.elevation_deg);
}
