// Which results depend on the device's texture-filter precision: Vulkan lets a GPU round trilinear
// weights to subTexelPrecisionBits (8 on most desktop GPUs); lavapipe filters with float weights.
// The test plugin "weights" (tests/plugins/weights_mode.cpp) computes the sheared-pair dOPD with a
// manual trilinear interpolation whose weights are rounded to a given number of bits, on lavapipe.
// Against the exact sheared difference: the midpoint rule through 8-bit weights fails at sub-voxel
// shears on axis-aligned views; through float weights it is the device's own DICVR; the exact
// integrator reads texels, never weights, and holds.
#include "render_helpers.hpp"
#include "test_support.hpp"

#include <interfero/reference/reference_opd.hpp>
#include <interfero/app/phantom.hpp>

#include <cmath>
#include <numbers>

using namespace interfero;

TEST_CASE("emulated 8-bit filter weights: the midpoint dOPD depends on them, the exact integrator does not", "[dicvr][weights][gpu]") {
  auto c = test::make_case(app::make_phantom("smooth", 40).take(), 40, 40);
  // (a map zero at the phantom's rim: docs/numerics.md, the rays grazing the box)
  c.index_map = scene::IndexMap::create({{0.0, 0.0}, {0.3, 0.0}, {0.6, 0.02}, {1.0, 0.03}}).take();
  c.frame.step_voxels = 0.5;
  const double angle = 0.0;
  for (const char* view : {"+z", "oblique"}) {
    c.frame.camera = std::string(view) == "+z" ? scene::axis_view(c.volume.extent(), "+z").take()
                                               : scene::orbit_camera(c.volume.extent(), 45, 30, 30);
    for (double shear : {0.01, 0.1}) {
      optics::ExactOpd ref(c.volume, c.stats, c.index_map);
      const double L = shear * c.volume.min_spacing();
      const auto want = ref.sheared_difference(c.frame.camera, c.frame.width, c.frame.height, L * std::cos(0.0), -L * std::sin(0.0));
      auto error_of = [&](const std::string& mode, const std::string& params, render::Integrator integrator) {
        c.frame.integrator = integrator;
        return test::compare_field(test::channel(test::render_one(c, mode, params), "dopd"), want).rel_rms();
      };
      const std::string sh = fmt::format(R"("shear_voxels": {}, "shear_angle_deg": {})", shear, angle);
      const double w8 = error_of("weights", "{\"weight_bits\": 8, " + sh + "}", render::Integrator::Midpoint);
      const double wf = error_of("weights", "{\"weight_bits\": 0, " + sh + "}", render::Integrator::Midpoint);
      const double device = error_of("dicvr", "{\"wavelength\": 1, \"modulation\": 1, " + sh + "}", render::Integrator::Midpoint);
      const double exact = error_of("dicvr", "{\"wavelength\": 1, \"modulation\": 1, " + sh + "}", render::Integrator::Exact);
      INFO(view << ", shear " << shear << " voxel: relative RMS error of the dOPD with 8-bit weights " << w8
                << ", float weights " << wf << ", the device's DICVR (midpoint) " << device << ", exact integrator " << exact);
      // Float weights emulated are what lavapipe's filter does.
      CHECK(std::abs(wf - device) <= 0.1 * device + 1e-6);
      // The exact integrator holds at every shear, whatever the filter.
      CHECK(exact <= 1e-3);
      // 8-bit weights: the midpoint rule's sub-voxel dOPD is off by far more than its own
      // discretisation (step 0.5). Measured: +z 0.01 voxel 17 % (float weights 2.0 %), +z 0.1
      // 2.0 % (1.4 %), oblique 0.01 5.6 % (2.0 %), oblique 0.1 1.64 % (1.64 %); exact 7e-6..1e-4.
      CHECK(w8 >= 0.99 * wf);
      if (shear == 0.01) CHECK(w8 >= 2.5 * wf);
      if (std::string(view) == "+z" && shear == 0.01) CHECK(w8 >= 0.1);
    }
  }
  REQUIRE_VALIDATION_CLEAN();
}
