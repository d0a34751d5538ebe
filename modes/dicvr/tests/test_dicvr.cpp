// DICVR on lavapipe: the sheared-pair dOPD against the exact difference of exact line integrals,
// sub-voxel shears on a thick slab, and what the pixel-difference form loses there.
#include "render_helpers.hpp"
#include "test_support.hpp"

#include <interfero/reference/reference_opd.hpp>
#include <interfero/app/phantom.hpp>

#include <cmath>
#include <numbers>

using namespace interfero;

namespace {
std::vector<double> exact_dopd(const test::RenderCase& c, double shear_vox, double angle_deg) {
  optics::ExactOpd ref(c.volume, c.stats, c.index_map);
  const double a = angle_deg * std::numbers::pi / 180.0, L = shear_vox * c.volume.min_spacing();
  return ref.sheared_difference(c.frame.camera, c.frame.width, c.frame.height, L * std::cos(a), -L * std::sin(a));
}
std::string params(double shear, double angle, const char* form = "sheared-pair") {
  return fmt::format(R"({{"shear_voxels": {}, "shear_angle_deg": {}, "form": "{}", "wavelength": 1, "modulation": 1}})",
                     shear, angle, form);
}
}  // namespace

TEST_CASE("sheared-pair dOPD matches the exact difference of exact integrals", "[dicvr][gpu]") {
  auto c = test::make_case(app::make_phantom("smooth", 40).take(), 48, 36);
  c.frame.step_voxels = 0.5;
  for (double angle : {0.0, 45.0, 200.0}) {
    auto img = test::render_one(c, "dicvr", params(1.0, angle));
    auto e = test::compare_field(test::channel(img, "dopd"), exact_dopd(c, 1.0, angle));
    INFO("shear 1 voxel at " << angle << " deg: relative RMS error " << e.rel_rms() << " (tolerance 2e-3), max " << e.max_abs);
    CHECK(e.ref_rms > 1e-3);
    CHECK(e.rel_rms() <= 2e-3);
  }
  // No shear, no difference: exactly zero.
  auto zero = test::render_one(c, "dicvr", params(0.0, 0.0));
  for (double d : test::channel(zero, "dopd")) REQUIRE(d == 0.0);
  REQUIRE_VALIDATION_CLEAN();
}

TEST_CASE("sub-voxel shear down to 0.01 voxel on a thick slab: dOPD within 1 %", "[dicvr][stiff][gpu]") {
  // A slab 240 voxels thick, smooth laterally; imaged at half the voxel resolution (a pixel is two
  // voxels), as a thick specimen often is.
  const int n = 32, depth = 240;
  auto v = scene::make_volume({n, n, depth}, scene::VoxelType::F32);
  auto* p = reinterpret_cast<float*>(v.data.data());
  for (int z = 0; z < depth; ++z)
    for (int y = 0; y < n; ++y)
      for (int x = 0; x < n; ++x)
        p[(size_t(z) * n + y) * n + x] = float(0.5 + 0.3 * std::sin(2 * std::numbers::pi * (x + 0.5) / 16.0) *
                                                         std::cos(2 * std::numbers::pi * (y + 0.5) / 20.0) +
                                               0.1 * std::sin(2 * std::numbers::pi * z / 50.0));
  auto c = test::make_case(std::move(v), n / 2, n / 2, 0.05);
  c.frame.camera = scene::axis_view(c.volume.extent(), "+z").take();
  c.frame.step_voxels = 0.5;
  double last_pair = 0;
  for (double shear : {0.5, 0.1, 0.01}) {
    const auto ref = exact_dopd(c, shear, 0.0);
    auto pair = test::compare_field(test::channel(test::render_one(c, "dicvr", params(shear, 0.0)), "dopd"), ref);
    auto pixdiff = test::compare_field(
        test::channel(test::render_one(c, "dicvr", params(shear, 0.0, "pixel-difference")), "dopd"), ref);
    INFO("shear " << shear << " voxel: sheared pair relative RMS error " << pair.rel_rms()
                  << " (tolerance 1e-2); pixel difference " << pixdiff.rel_rms() << "; reference RMS " << pair.ref_rms);
    CHECK(pair.rel_rms() <= 1e-2);
    // The pixel-difference form differences the OPD image across whole pixels: it misses the
    // sub-pixel structure the shear samples, and loses far more than the sheared pair.
    CHECK(pixdiff.rel_rms() >= 5 * pair.rel_rms());
    last_pair = pair.rel_rms();
  }
  CHECK(last_pair <= 1e-2);
  REQUIRE_VALIDATION_CLEAN();
}

TEST_CASE("DICVR parameters are checked", "[dicvr][gpu]") {
  auto r = render::Renderer::create(test::gpu_context()).take();
  auto m = test::test_registry().load("dicvr").value();
  auto bad = r->add_mode(*m, R"({"form": "fourier"})");
  REQUIRE_FALSE(bad.ok());
  CHECK(bad.error().message == "$.modes.dicvr.form: must be \"sheared-pair\" or \"pixel-difference\"");
  CHECK_FALSE(r->add_mode(*m, R"({"shear_voxels": "one"})").ok());
  CHECK_FALSE(r->add_mode(*m, R"({"modulation": 2})").ok());
  CHECK(r->add_mode(*m, R"({"shear_voxels": 0.25, "shear_angle_deg": 90, "wavelength": "auto"})").ok());
  REQUIRE_VALIDATION_CLEAN();
}
