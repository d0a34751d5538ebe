// The exact integrator on the sheared pair (engine/shaders/pl_exact.glsl): the dOPD is the exact
// OPD of the ray minus the exact OPD of its twin, so a sub-voxel shear is as exact as the OPD,
// with no filter weights in it (DESIGN: a device's 8-bit weights cost +17 %/-22 % at 0.01 voxel).
#include "render_helpers.hpp"
#include "test_support.hpp"

#include <interfero/reference/reference_opd.hpp>
#include <interfero/app/phantom.hpp>

#include <cmath>
#include <numbers>

using namespace interfero;

TEST_CASE("exact integrator: sheared-pair dOPD at 1, 0.1 and 0.01 voxel, axis-aligned and oblique", "[dicvr][exact][gpu]") {
  auto c = test::make_case(app::make_phantom("smooth", 40).take(), 48, 36);
  // (a map zero at the phantom's rim: see test_opd_exact.cpp for the rays grazing the box)
  c.index_map = scene::IndexMap::create({{0.0, 0.0}, {0.3, 0.0}, {0.6, 0.02}, {1.0, 0.03}}).take();
  c.frame.integrator = render::Integrator::Exact;
  for (const char* view : {"oblique", "+z"}) {
    c.frame.camera = std::string(view) == "+z" ? scene::axis_view(c.volume.extent(), "+z").take()
                                               : scene::orbit_camera(c.volume.extent(), 45, 30, 30);
    for (double shear : {1.0, 0.1, 0.01}) {
      for (double step : {1.0, 4.0}) {
        c.frame.step_voxels = step;
        const std::string params = fmt::format(
            R"({{"shear_voxels": {}, "shear_angle_deg": 30, "form": "sheared-pair", "wavelength": 1, "modulation": 1}})", shear);
        auto img = test::render_one(c, "dicvr", params);
        optics::ExactOpd ref(c.volume, c.stats, c.index_map);
        const double a = 30.0 * std::numbers::pi / 180.0, L = shear * c.volume.min_spacing();
        const auto want = ref.sheared_difference(c.frame.camera, c.frame.width, c.frame.height, L * std::cos(a), -L * std::sin(a));
        const auto e = test::compare_field(test::channel(img, "dopd"), want);
        INFO(view << ", shear " << shear << " voxel, step " << step << ": relative RMS " << e.rel_rms() << ", max "
                  << e.max_abs << " (reference RMS " << e.ref_rms << ")");
        // Measured: max |error| 1.0e-7 to 2.8e-7 length units at every shear and step (the float
        // rounding of two OPDs of about 1), so 9e-7 to 1.1e-4 relative as the dOPD shrinks with the
        // shear; the midpoint rule with a device's 8-bit filter weights is 17 % off at 0.01 voxel.
        CHECK(e.ref_rms > 0);
        CHECK(e.max_abs <= 5e-7);
        CHECK(e.rel_rms() <= 3e-4);
      }
    }
  }
  REQUIRE_VALIDATION_CLEAN();
}

TEST_CASE("a float volume on a large baseline: the sub-voxel dOPD as accurate as without it", "[dicvr][stiff][gpu]") {
  // The smooth specimen as float32, and again plus 1e4 ranges (a density on a large baseline), each
  // against the exact sheared difference of its own data (in double). Uploaded as it is, the device
  // would filter texels of ~1e4 ranges, whose float rounding (1e-3 of the range) differs between
  // the ray and its twin 0.01 voxel away; stored normalised, both volumes are filtered in [0, 1].
  auto plain = app::make_phantom("smooth", 40).take();
  auto stats = scene::sanitize_volume(plain, scene::NonFinitePolicy::Error, "t").take();
  REQUIRE(plain.type == scene::VoxelType::F32);
  auto shifted = plain;
  const double range = stats.max - stats.min;
  auto* p = reinterpret_cast<float*>(shifted.data.data());
  for (uint64_t i = 0; i < shifted.voxel_count(); ++i) p[i] = float(double(p[i]) + 1e4 * range);
  const double shear = 0.01, angle = 30.0;
  const std::string params = fmt::format(
      R"({{"shear_voxels": {}, "shear_angle_deg": {}, "form": "sheared-pair", "wavelength": 1, "modulation": 1}})", shear, angle);
  auto error_of = [&](const scene::Volume& v, render::Integrator integrator) {
    auto c = test::make_case(v, 48, 36);
    c.frame.integrator = integrator;
    optics::ExactOpd ref(c.volume, c.stats, c.index_map);
    const double a = angle * std::numbers::pi / 180.0, L = shear * c.volume.min_spacing();
    return test::compare_field(test::channel(test::render_one(c, "dicvr", params), "dopd"),
                               ref.sheared_difference(c.frame.camera, c.frame.width, c.frame.height, L * std::cos(a), -L * std::sin(a)));
  };
  for (const auto integrator : {render::Integrator::Midpoint, render::Integrator::Exact}) {
    const auto ea = error_of(plain, integrator), eb = error_of(shifted, integrator);
    INFO((integrator == render::Integrator::Exact ? "exact" : "midpoint") << ": dOPD at a 0.01-voxel shear, relative RMS "
         << ea.rel_rms() << " without the baseline, " << eb.rel_rms() << " with it (max " << eb.max_abs << ")");
    CHECK(ea.ref_rms > 0);
    CHECK(eb.rel_rms() <= 2 * ea.rel_rms() + 1e-4);
  }
  REQUIRE_VALIDATION_CLEAN();
}
