#include "render_helpers.hpp"

#include "test_support.hpp"

#include <cmath>

namespace interfero::test {

plugin::ModeRegistry& test_registry() {
  static plugin::ModeRegistry reg({INTERFERO_TEST_PLUGIN_DIR, INTERFERO_MODE_DIR});
  return reg;
}

render::ModeImage render_one(const RenderCase& c, const std::string& mode, const std::string& params) {
  auto r = render::Renderer::create(gpu_context()).take();
  REQUIRE(r->set_volume(c.volume, c.stats).ok());
  r->set_transfer_function(c.tf);
  auto loaded = test_registry().load(mode);
  REQUIRE(loaded.ok());
  auto st = r->add_mode(*loaded.value(), params);
  INFO((st.ok() ? "" : st.error().message));
  REQUIRE(st.ok());
  auto images = r->render(c.frame);
  INFO((images.ok() ? "" : images.error().message));
  REQUIRE(images.ok());
  REQUIRE(images->size() == 1);
  return std::move(images->front());
}

optics::ReferenceSettings reference_settings(const render::FrameSettings& f) {
  optics::ReferenceSettings s;
  s.width = f.width;
  s.height = f.height;
  s.camera = f.camera;
  s.step_voxels = f.step_voxels;
  s.background = f.background;
  s.termination_alpha = f.termination_alpha;
  return s;
}

ImageError compare_rgba(const std::vector<float>& gpu, const std::vector<double>& ref) {
  ImageError e;
  REQUIRE(gpu.size() == ref.size());
  double sum2 = 0;
  for (size_t i = 0; i < gpu.size(); ++i) {
    const double d = std::abs(double(gpu[i]) - ref[i]);
    if (!(d <= e.max_abs)) {  // catches NaN too
      e.max_abs = std::isnan(d) ? 1e30 : d;
      e.worst_index = i;
    }
    sum2 += d * d;
  }
  e.rms = std::sqrt(sum2 / double(gpu.size()));
  return e;
}

}  // namespace interfero::test
