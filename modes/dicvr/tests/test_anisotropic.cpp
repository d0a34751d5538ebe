// OPD and dOPD on a volume whose voxels are not cubes (spacing 0.7 x 1 x 1.6), seen along oblique
// rays, against the exact line integrals: the step is in voxels of the smallest spacing, the twin's
// shear in length units, and the box, the cell walk and the trilinear coordinates each scale by axis
// (the numerics issue's list: these paths were untested with anisotropic spacing).
#include "render_helpers.hpp"
#include "test_support.hpp"

#include <interfero/reference/reference_opd.hpp>
#include <interfero/app/phantom.hpp>

#include <cmath>
#include <numbers>

using namespace interfero;

TEST_CASE("OPD and dOPD with anisotropic spacing and oblique rays match the exact integrals", "[pcvr][dicvr][opd][gpu]") {
  auto v = app::make_phantom("smooth", 40).take();
  v.spacing = {0.7, 1.0, 1.6};
  auto c = test::make_case(std::move(v), 48, 36);
  c.frame.step_voxels = 0.5;
  optics::ExactOpd exact(c.volume, c.stats, c.index_map);
  for (const auto& [az, el] : {std::pair{35.0, 25.0}, std::pair{118.0, -40.0}}) {
    c.frame.camera = scene::orbit_camera(c.volume.extent(), az, el, 30);
    INFO("azimuth " << az << ", elevation " << el);
    auto pcvr = test::render_one(c, "pcvr", R"({"wavelength": 1, "modulation": 1})");
    const auto e = test::compare_field(test::channel(pcvr, "opd"), exact.image(c.frame.camera, c.frame.width, c.frame.height));
    // Measured on lavapipe at step 0.5: 2.7e-5 and 3.4e-5 (the isotropic test's figure at this step).
    INFO("OPD: relative RMS error " << e.rel_rms() << " (tolerance 2e-4), max " << e.max_abs << " length units");
    CHECK(e.ref_rms > 0.03);
    CHECK(e.rel_rms() <= 2e-4);
    const double a = 30.0 * std::numbers::pi / 180.0, L = 1.0 * c.volume.min_spacing();
    auto dicvr = test::render_one(c, "dicvr", R"({"shear_voxels": 1, "shear_angle_deg": 30, "wavelength": 1, "modulation": 1})");
    const auto d = test::compare_field(test::channel(dicvr, "dopd"),
                                       exact.sheared_difference(c.frame.camera, c.frame.width, c.frame.height,
                                                                L * std::cos(a), -L * std::sin(a)));
    // Measured: 4.2e-4 and 8.2e-4 at the two views; the isotropic test allows 2e-3 for a one-voxel shear.
    INFO("dOPD: relative RMS error " << d.rel_rms() << " (tolerance 2e-3), max " << d.max_abs << " length units");
    CHECK(d.ref_rms > 1e-3);
    CHECK(d.rel_rms() <= 2e-3);
  }
  REQUIRE_VALIDATION_CLEAN();
}
