// The X-ray mode against a CPU reference, on a volume forced into bricks, with the slicer's slab on:
// the transmission the mode stores (alpha) against exp(-integral of kappa ds) over the slab, with the
// line integral from the engine's exact integrator of a piecewise-linear map over the trilinear field
// (optics::ExactOpd, given kappa as its map), on lavapipe with the validation layer on.
// usage: test_xray PLUGIN_FILE
#include <interfero/gpu/context.hpp>
#include <interfero/reference/reference_opd.hpp>
#include <interfero/plugin/mode_registry.hpp>
#include <interfero/render/renderer.hpp>
#include <interfero/app/phantom.hpp>

#include <cmath>
#include <cstdio>

using namespace interfero;

int fail(const std::string& why) {
  std::fprintf(stderr, "FAIL: %s\n", why.c_str());
  return 1;
}

int main(int argc, char** argv) {
  if (argc != 2) return fail("usage: test_xray PLUGIN_FILE");
  auto v = app::make_phantom("cell", 48).take();
  auto st = scene::sanitize_volume(v, scene::NonFinitePolicy::Error, "cell").take();
  auto ctx = gpu::Context::create({true, "", {}, {}}).take();
  auto r = render::Renderer::create(*ctx).take();
  render::BrickBudget budget;
  budget.max_brick_bytes = 48ull * 48 * 12 * 4;  // about four bricks along one axis
  r->set_brick_budget(budget);
  if (!r->set_volume(v, st).ok()) return fail("set_volume");
  if (!r->device_plan() || r->device_plan()->layout.pieces() < 3) return fail("the volume was not cut into bricks");
  auto mode = plugin::load_mode_file(argv[1], "xray");
  if (!mode) return fail(mode.error().message);
  // kappa per length unit: zero below 10 % of the range, a kink at 50 % (the reference's adaptive
  // path integrates across the kinks).
  const char* params = R"({"absorption": [[0.1, 0], [0.5, 0.02], [1, 0.08]]})";
  if (!r->add_mode(*mode.value(), params).ok()) return fail("add_mode");

  render::FrameSettings f;
  f.width = 48;
  f.height = 40;
  f.step_voxels = 0.25;
  f.camera = scene::orbit_camera(v.extent(), 35, 25, 30);
  scene::Slab slab;
  slab.normal = glm::normalize(glm::dvec3(0.3, 0.2, 1.0));
  slab.plane = glm::dot(glm::dvec3(24, 24, 24), slab.normal) + 3.0;
  slab.half = 9.0;
  f.slab = slab;
  auto img = r->render(f);
  if (!img) return fail(img.error().message);

  auto kappa = scene::IndexMap::create({{0.1, 0.0}, {0.5, 0.02}, {1.0, 0.08}}).take();
  optics::ExactOpd exact(v, st, kappa);
  exact.set_slab(slab);
  const auto integral = exact.image(f.camera, f.width, f.height);
  // The midpoint rule at step 0.25 voxel against the exact integral: second order, about 1e-4 of
  // the integral (the OPD tests' figure at this step) and the slab's faces cut segments the
  // device samples at their midpoints too, and a segment across one of the map's kinks is first order.
  // Measured on lavapipe: 2.2e-4 at worst, 6.4e-6 on average (253 of 1920 pixels absorb); allowed:
  // 1e-3 and 5e-5.
  double worst = 0, sum = 0, inside = 0;
  for (size_t i = 0; i < integral.size(); ++i) {
    const double t_ref = std::exp(-integral[i]);
    const double t = img->front().rgba[4 * i + 3];
    worst = std::max(worst, std::abs(t - t_ref));
    sum += std::abs(t - t_ref);
    inside += integral[i] > 1e-3;
  }
  std::printf("xray: %zu bricks, %g pixels absorb, transmission error max %.3g mean %.3g\n",
              r->device_plan()->layout.pieces(), inside, worst, sum / double(integral.size()));
  if (inside < 0.1 * double(integral.size())) return fail("too few pixels see the specimen for the test to mean anything");
  if (worst > 1e-3 || sum / double(integral.size()) > 5e-5) return fail("transmission differs from the reference");
  // The same through the exact integrator (docs/numerics.md) at a step of one voxel, the most a
  // bricked volume allows it: the attenuation integral exact to rounding, the slab's faces and the
  // map's kinks included.
  f.integrator = render::Integrator::Exact;
  f.step_voxels = 1.0;
  auto exact_img = r->render(f);
  if (!exact_img) return fail(exact_img.error().message);
  double exact_worst = 0, exact_sum = 0;
  for (size_t i = 0; i < integral.size(); ++i) {
    const double d = std::abs(double(exact_img->front().rgba[4 * i + 3]) - std::exp(-integral[i]));
    exact_worst = std::max(exact_worst, d);
    exact_sum += d;
  }
  std::printf("xray, exact integrator at step 1: transmission error max %.3g mean %.3g\n", exact_worst,
              exact_sum / double(integral.size()));
  // Measured on lavapipe: max 8.0e-5, mean 1.8e-7 (the midpoint rule at step 0.25: 2.2e-4 and
  // 6.4e-6). The worst pixels are the device-against-reference floor of this noisy specimen
  // (docs/numerics.md: the device's and the reference's rays differ slightly), not the integrator.
  if (exact_worst > 1.5e-4 || exact_sum / double(integral.size()) > 1e-6)
    return fail("the exact integrator's transmission differs from the reference");
  if (!ctx->validation_messages().empty()) return fail("validation: " + ctx->validation_messages().front());
  return 0;
}
