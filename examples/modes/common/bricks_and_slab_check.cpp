// A channel mode renders the same on a volume forced into bricks as on one image, and the
// slicer's slab changes what it integrates: the check the mip and gradient examples run against
// the installed SDK (lavapipe, validation layer on).
// usage: bricks_and_slab_check PLUGIN_FILE MODE TOLERANCE
//   TOLERANCE: largest |difference| allowed between the bricked and the whole image. Not 0 even for
//   max: a brick's texture coordinate along the cut axis is computed from the brick's own origin,
//   which rounds a sample's trilinear weights differently (measured: 1.1e-6 for MIP on the cell
//   phantom); a sum also restarts its compensation at each brick.
#include <interfero/gpu/context.hpp>
#include <interfero/plugin/mode_registry.hpp>
#include <interfero/render/renderer.hpp>
#include <interfero/app/phantom.hpp>

#include <cmath>
#include <cstdio>
#include <cstdlib>

using namespace interfero;

namespace {

int fail(const std::string& why) {
  std::fprintf(stderr, "FAIL: %s\n", why.c_str());
  return 1;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 4) return fail("usage: bricks_and_slab_check PLUGIN_FILE MODE TOLERANCE");
  const double tolerance = std::atof(argv[3]);
  auto v = app::make_phantom("cell", 48).take();
  auto st = scene::sanitize_volume(v, scene::NonFinitePolicy::Error, "cell").take();
  auto ctx = gpu::Context::create({true, "", {}, {}}).take();
  auto mode = plugin::load_mode_file(argv[1], argv[2]);
  if (!mode) return fail(mode.error().message);
  render::FrameSettings f;
  f.width = 48;
  f.height = 40;
  f.camera = scene::orbit_camera(v.extent(), 35, 25, 30);
  auto render_with = [&](uint64_t brick_bytes, bool slab, size_t& bricks) -> std::vector<float> {
    auto r = render::Renderer::create(*ctx).take();
    render::BrickBudget budget;
    budget.max_brick_bytes = brick_bytes;
    r->set_brick_budget(budget);
    if (!r->set_volume(v, st).ok() || !r->add_mode(*mode.value(), "{}").ok()) return {};
    bricks = r->device_plan()->layout.pieces();
    render::FrameSettings g = f;
    if (slab) g.slab = scene::Slab{{0, 0, 1}, 24.0, 6.0};
    auto img = r->render(g);
    if (!img) {
      std::fprintf(stderr, "%s\n", img.error().message.c_str());
      return {};
    }
    return img->front().rgba;
  };
  size_t one = 0, many = 0, sliced = 0;
  const auto whole = render_with(0, false, one);
  const auto bricked = render_with(48ull * 48 * 12 * 4, false, many);
  const auto slab = render_with(48ull * 48 * 12 * 4, true, sliced);
  if (whole.empty() || bricked.empty() || slab.empty()) return fail("a render failed");
  if (one != 1 || many < 3) return fail("expected one image, then at least three bricks");
  double worst = 0;
  size_t changed = 0;
  for (size_t i = 0; i < whole.size(); ++i) {
    worst = std::max(worst, double(std::abs(whole[i] - bricked[i])));
    changed += std::abs(whole[i] - slab[i]) > 1e-3f;
  }
  std::printf("%s: %zu bricks, max |bricked - whole| %.3g (tolerance %.3g); the slab changed %zu of %zu values\n",
              argv[2], many, worst, tolerance, changed, whole.size());
  if (worst > tolerance) return fail("the bricked image differs from the whole one");
  if (changed < whole.size() / 20) return fail("the slab changed (almost) nothing: is it ignored?");
  if (!ctx->validation_messages().empty()) return fail("validation: " + ctx->validation_messages().front());
  return 0;
}
