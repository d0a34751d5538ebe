// Golden images per mode, compared in 8-bit sRGB with per-test tolerances from
// tests/golden/tolerances.json. A failing test writes the actual and the difference image to
// build/<preset>/test-output/golden/. Bless new goldens with `./interfero bless`
// (INTERFERO_BLESS=1 for this test), then look at them before committing.
#include "render_helpers.hpp"
#include "test_support.hpp"

#include <interfero/io/image_io.hpp>
#include <interfero/app/phantom.hpp>

#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdlib>
#include <fstream>

using namespace interfero;
namespace fs = std::filesystem;

namespace {

struct Tolerance {
  int max_levels = 0;
  double mean_levels = 0;
};

Tolerance tolerance_for(const std::string& name) {
  std::ifstream f(test::source_dir() / "tests/golden/tolerances.json");
  REQUIRE(f.good());
  auto j = nlohmann::json::parse(f);
  INFO("no tolerance entry for golden '" << name << "' in tests/golden/tolerances.json");
  REQUIRE(j.contains(name));
  return {j[name].at("max_levels").get<int>(), j[name].at("mean_levels").get<double>()};
}

void check_golden(const std::string& name, const render::ModeImage& img) {
  test::dump_for_identity(img);
  const fs::path out_dir = fs::path(INTERFERO_TEST_SCRATCH) / "../test-output/golden";
  fs::create_directories(out_dir);
  const fs::path actual = out_dir / (name + ".actual.png");
  REQUIRE(io::write_png(actual, img.width, img.height, img.rgba, img.display_lo, img.display_hi, {}).ok());
  const fs::path golden = test::source_dir() / "tests/golden" / (name + ".png");
  if (const char* bless = std::getenv("INTERFERO_BLESS"); bless && std::string(bless) == "1") {
    fs::copy_file(actual, golden, fs::copy_options::overwrite_existing);
    WARN("blessed " << golden.string());
    return;
  }
  INFO("golden " << golden.string() << " is missing: run ./interfero bless");
  REQUIRE(fs::exists(golden));
  auto a = io::read_png(actual).take();
  auto g = io::read_png(golden).take();
  REQUIRE(a.width == g.width);
  REQUIRE(a.height == g.height);
  const Tolerance tol = tolerance_for(name);
  io::PngImage diff = a;
  int max_d = 0;
  double sum = 0;
  for (size_t i = 0; i < a.rgba.size(); ++i) {
    if (i % 4 == 3) {
      diff.rgba[i] = 255;
      continue;
    }
    const int d = std::abs(int(a.rgba[i]) - int(g.rgba[i]));
    max_d = std::max(max_d, d);
    sum += d;
    diff.rgba[i] = uint8_t(std::min(255, d * 16));
  }
  const double mean = sum / double(a.rgba.size() / 4 * 3);
  if (max_d > tol.max_levels || mean > tol.mean_levels)
    REQUIRE(io::write_png_rgba8(out_dir / (name + ".diff.png"), diff).ok());
  INFO(name << ": max difference " << max_d << " levels (tolerance " << tol.max_levels << "), mean " << mean
            << " (tolerance " << tol.mean_levels << "); actual and diff in " << out_dir.string());
  CHECK(max_d <= tol.max_levels);
  CHECK(mean <= tol.mean_levels);
}

test::RenderCase cell_case(int n, int w, int h) {
  test::RenderCase c;
  c.volume = app::make_phantom("cell", n).take();
  c.stats = scene::sanitize_volume(c.volume, scene::NonFinitePolicy::Error, "cell").take();
  c.frame.width = w;
  c.frame.height = h;
  c.frame.camera = scene::orbit_camera(c.volume.extent(), 45, 30, 30);
  return c;
}

}  // namespace

TEST_CASE("golden: DVR of the cell specimen, three-quarter view", "[golden][dvr][gpu]") {
  auto c = cell_case(96, 160, 120);
  check_golden("dvr_cell_threequarter", test::render_one(c, "dvr"));
  REQUIRE_VALIDATION_CLEAN();
}

TEST_CASE("golden: DVR of the cell specimen along +z", "[golden][dvr][gpu]") {
  auto c = cell_case(96, 96, 96);
  c.frame.camera = scene::axis_view(c.volume.extent(), "+z").take();
  check_golden("dvr_cell_plus_z", test::render_one(c, "dvr"));
  REQUIRE_VALIDATION_CLEAN();
}

TEST_CASE("golden: PCVR and DICVR of the cell specimen, three-quarter view", "[golden][pcvr][dicvr][gpu]") {
  auto c = cell_case(96, 160, 120);
  c.index_map = scene::IndexMap::linear(0.03, c.stats.min, c.stats.max, c.stats).take();
  check_golden("pcvr_cell_threequarter", test::render_one(c, "pcvr", R"({"wavelength": "auto"})"));
  check_golden("dicvr_cell_threequarter", test::render_one(c, "dicvr", R"({"wavelength": "auto"})"));
  check_golden("pcvr_mw_cell_threequarter",
               test::render_one(c, "pcvr-mw", R"({"wavelength_points": [[0.2, 0.2, 1.0], [0.8, 0.8, 4.0]]})"));
  REQUIRE_VALIDATION_CLEAN();
}
