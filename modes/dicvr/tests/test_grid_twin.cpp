// DICVR's twin on the pixel grid (dicvr_mode.hpp grid_shift, shaders/grid_difference.comp): in an
// orthographic frame whose shear is whole pixel steps, the twin is the neighbouring pixel's own ray,
// so one cast of the OPD gives the dOPD; where p + k leaves the region the sheared pair is cast over
// that band. The result must be the sheared pair's, and the exact difference's.
#include "render_helpers.hpp"
#include "test_support.hpp"

#include <interfero/reference/reference_opd.hpp>
#include <interfero/render/composite.hpp>
#include <interfero/app/phantom.hpp>

#include <nlohmann/json.hpp>

#include <cmath>
#include <numbers>

using namespace interfero;

TEST_CASE("DICVR's twin on the pixel grid: the sheared pair's dOPD from one cast, and the exact difference", "[dicvr][gpu]") {
  auto c = test::make_case(app::make_phantom("smooth", 40).take(), 40, 40);
  c.index_map = scene::IndexMap::create({{0.0, 0.0}, {0.3, 0.0}, {0.6, 0.02}, {1.0, 0.03}}).take();
  c.frame.camera = scene::axis_view(c.volume.extent(), "+z").take();  // one pixel a voxel
  c.frame.integrator = render::Integrator::Exact;
  optics::ExactOpd ref(c.volume, c.stats, c.index_map);
  // Along +x, along -y (on screen up), two voxels along -x: each band of the frame's edge in turn.
  for (const auto& [amount, angle] : {std::pair{1.0, 0.0}, std::pair{1.0, 90.0}, std::pair{2.0, 180.0}}) {
    auto params = [&](bool grid) {
      return fmt::format(R"({{"shear_voxels": {}, "shear_angle_deg": {}, "wavelength": 1, "modulation": 1, "grid_twin": {}}})",
                         amount, angle, grid ? "true" : "false");
    };
    // Over a rectangular lens in the middle of the frame, whose edges cut through the specimen: there
    // the twins leave the region where the dOPD is large (a lens's pixels outside it are 0).
    auto lens = [&](bool grid) {
      auto r = render::Renderer::create(test::gpu_context()).take();
      REQUIRE(r->set_volume(c.volume, c.stats).ok());
      r->set_transfer_function(c.tf);
      r->set_index_map(c.index_map);
      REQUIRE(r->add_mode(*test::test_registry().load("dicvr").value(), params(grid), render::rect_region(0.3, 0.3, 0.4, 0.4, 0)).ok());
      auto images = r->render(c.frame);
      REQUIRE(images.ok());
      // The same frame again runs nothing (the grid's passes cache like the pair's).
      REQUIRE(r->render(c.frame).ok());
      std::string again;
      for (const auto& e : r->graph().executed_this_frame()) again += e + " ";
      INFO("ran again: " << again);
      CHECK(r->graph().executed_this_frame().empty());
      return std::move(images->front());
    };
    const auto grid = lens(true), pair = lens(false);
    CHECK(nlohmann::json::parse(grid.params_json)["twin"] == "pixel grid");
    CHECK(nlohmann::json::parse(pair.params_json)["twin"] == "sheared ray");
    const double a = angle * std::numbers::pi / 180.0, L = amount * c.volume.min_spacing();
    auto want = ref.sheared_difference(c.frame.camera, c.frame.width, c.frame.height, L * std::cos(a), -L * std::sin(a));
    const int x0 = 12, x1 = 28, y0 = 12, y1 = 28;  // the lens's pixels: [0.3, 0.7) of 40
    for (int y = 0; y < c.frame.height; ++y)
      for (int x = 0; x < c.frame.width; ++x)
        if (x < x0 || x >= x1 || y < y0 || y >= y1) want[size_t(y) * size_t(c.frame.width) + size_t(x)] = 0;
    const auto g = test::channel(grid, "dopd"), p = test::channel(pair, "dopd");
    const auto eg = test::compare_field(g, want), ep = test::compare_field(p, want), gp = test::compare_field(g, p);
    INFO("shear " << amount << " voxel at " << angle << " deg: grid max |error| " << eg.max_abs << ", pair " << ep.max_abs
                  << ", grid - pair " << gp.max_abs << " (reference RMS " << eg.ref_rms << ")");
    CHECK(eg.ref_rms > 0.01);
    // The same rays: the exact integrator's 1e-7-level rounding of two OPDs, as the pair's (5e-7).
    CHECK(eg.max_abs <= 5e-7);
    CHECK(gp.max_abs <= 5e-7);
    // The edge band (where p + k leaves the frame: the pair cast there) must carry a dOPD, or the
    // comparison above would not see a wrong band.
    const int kx = int(std::lround(amount * std::cos(a))), ky = int(std::lround(-amount * std::sin(a)));
    double band = 0;
    for (int y = 0; y < c.frame.height; ++y)
      for (int x = 0; x < c.frame.width; ++x)
        if (x >= x0 && x < x1 && y >= y0 && y < y1 && (x + kx < x0 || x + kx >= x1 || y + ky < y0 || y + ky >= y1))
          band = std::max(band, std::abs(want[size_t(y) * size_t(c.frame.width) + size_t(x)]));
    INFO("the band's largest |dOPD| " << band);
    CHECK(band > 1e-3);
  }
  // Not on the grid: 45 degrees, and a perspective camera, keep the second ray.
  const auto oblique = test::render_one(c, "dicvr", R"({"shear_voxels": 1, "shear_angle_deg": 45, "wavelength": 1, "modulation": 1})");
  CHECK(nlohmann::json::parse(oblique.params_json)["twin"] == "sheared ray");
  c.frame.camera = scene::orbit_camera(c.volume.extent(), 45, 30, 30);
  const auto persp = test::render_one(c, "dicvr", R"({"shear_voxels": 1, "shear_angle_deg": 0, "wavelength": 1, "modulation": 1})");
  CHECK(nlohmann::json::parse(persp.params_json)["twin"] == "sheared ray");
  REQUIRE_VALIDATION_CLEAN();
}
