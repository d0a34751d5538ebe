#include "render_helpers.hpp"

#include "test_support.hpp"

#include <interfero/io/image_io.hpp>

#include <algorithm>
#include <cctype>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <cmath>

namespace interfero::test {

plugin::ModeRegistry& test_registry() {
  static plugin::ModeRegistry reg({INTERFERO_TEST_PLUGIN_DIR, INTERFERO_MODE_DIR});
  return reg;
}

void dump_for_identity(const render::ModeImage& img) {
  const char* dir = std::getenv("INTERFERO_PIXEL_DUMP");
  if (!dir || !*dir || img.rgba.empty()) return;
  static std::map<std::string, int> counts;
  std::string test = Catch::getResultCapture().getCurrentTestName();
  for (char& ch : test)
    if (!std::isalnum(static_cast<unsigned char>(ch)) && ch != '-') ch = '_';
  const int n = ++counts[test];
  const auto file = std::filesystem::path(dir) / test / fmt::format("{:03}-{}.exr", n, img.instance.empty() ? img.mode : img.instance);
  std::filesystem::create_directories(file.parent_path());
  const size_t px = size_t(img.width) * size_t(img.height);
  std::vector<io::ImageChannel> chans;
  const char* names[4] = {"R", "G", "B", "A"};
  for (int k = 0; k < 4; ++k) {
    io::ImageChannel ch{names[k], "", std::vector<float>(px)};
    for (size_t i = 0; i < px; ++i) ch.values[i] = img.rgba[4 * i + size_t(k)];
    chans.push_back(std::move(ch));
  }
  for (const auto& e : img.extra) {
    chans.push_back({e.name, e.unit, e.values});
    if (!e.low.empty()) chans.push_back({e.name + "_lo", e.unit, e.low});
  }
  REQUIRE(io::write_exr(file, img.width, img.height, chans, {}).ok());
}

render::ModeImage render_one(const RenderCase& c, const std::string& mode, const std::string& params) {
  auto r = render::Renderer::create(gpu_context()).take();
  REQUIRE(r->set_volume(c.volume, c.stats).ok());
  r->set_transfer_function(c.tf);
  r->set_index_map(c.index_map);
  auto loaded = test_registry().load(mode);
  REQUIRE(loaded.ok());
  auto st = r->add_mode(*loaded.value(), params);
  INFO((st.ok() ? "" : st.error().message));
  REQUIRE(st.ok());
  auto images = r->render(c.frame);
  INFO((images.ok() ? "" : images.error().message));
  REQUIRE(images.ok());
  REQUIRE(images->size() == 1);
  dump_for_identity(images->front());
  return std::move(images->front());
}

ThreeChannels render_dvr_pcvr_dicvr(const RenderCase& c, const render::BrickBudget& budget) {
  auto r = render::Renderer::create(gpu_context()).take();
  r->set_brick_budget(budget);
  REQUIRE(r->set_volume(c.volume, c.stats).ok());
  r->set_transfer_function(c.tf);
  r->set_index_map(c.index_map);
  for (const char* m : {"dvr", "pcvr", "dicvr"}) {
    auto loaded = test_registry().load(m);
    REQUIRE(loaded.ok());
    // A shear of 0.7 voxel: near a brick cut many twins land in the neighbouring brick.
    REQUIRE(r->add_mode(*loaded.value(), std::string(m) == "dicvr" ? R"({"shear_voxels": 0.7})" : "{}").ok());
  }
  auto images = r->render(c.frame);
  INFO((images.ok() ? "" : images.error().message));
  REQUIRE(images.ok());
  ThreeChannels o;
  for (const auto& img : *images) dump_for_identity(img);
  o.dvr = (*images)[0].rgba;
  o.opd = channel((*images)[1], "opd");
  o.dopd = channel((*images)[2], "dopd");
  o.bricks = r->device_plan()->layout.pieces();
  o.streamed = r->device_plan()->streamed;
  o.uploads = r->counters().brick_uploads;
  REQUIRE_VALIDATION_CLEAN();
  return o;
}

RenderCase make_case(scene::Volume v, int width, int height, double delta_n) {
  RenderCase c;
  c.volume = std::move(v);
  c.stats = scene::sanitize_volume(c.volume, scene::NonFinitePolicy::Error, "test").take();
  c.index_map = scene::IndexMap::linear(delta_n, c.stats.min, c.stats.max > c.stats.min ? c.stats.max : c.stats.min + 1,
                                        c.stats)
                    .take();
  c.frame.width = width;
  c.frame.height = height;
  c.frame.camera = scene::orbit_camera(c.volume.extent(), 45, 30, 30);
  return c;
}

std::vector<double> to_double(const std::vector<float>& v) { return {v.begin(), v.end()}; }

std::vector<double> channel(const render::ModeImage& img, const std::string& name) {
  for (const auto& e : img.extra)
    if (e.name == name) {
      std::vector<double> v(e.values.size());
      for (size_t i = 0; i < v.size(); ++i) v[i] = e.value(i);  // (a compensated channel: both words)
      return v;
    }
  FAIL("mode image has no channel " << name);
  return {};
}

FieldError compare_field(const std::vector<double>& got, const std::vector<double>& ref) {
  REQUIRE(got.size() == ref.size());
  FieldError e;
  double s2 = 0, r2 = 0;
  for (size_t i = 0; i < got.size(); ++i) {
    const double d = std::abs(got[i] - ref[i]);
    e.max_abs = std::isnan(d) ? 1e30 : std::max(e.max_abs, d);
    s2 += d * d;
    r2 += ref[i] * ref[i];
  }
  e.rms = std::sqrt(s2 / double(got.size()));
  e.ref_rms = std::sqrt(r2 / double(got.size()));
  return e;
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

void check_multi_wavelength(const RenderCase& c, const std::string& multi, const std::string& single) {
  auto max_difference = [](const std::vector<float>& a, const std::vector<float>& b) {
    REQUIRE(a.size() == b.size());
    double d = 0;
    for (size_t i = 0; i < a.size(); ++i) d = std::max(d, double(std::abs(a[i] - b[i])));
    return d;
  };
  const std::string optics = R"("phase_rad": 1.0, "modulation": 0.8)";
  for (double lambda : {0.7, 2.0}) {
    INFO(multi << " against " << single << " at lambda " << lambda);
    const auto mw = render_one(c, multi, fmt::format(R"({{"wavelength_points": [[0.5, 0.5, {}]], {}}})", lambda, optics));
    const auto one = render_one(c, single, fmt::format(R"({{"wavelength": {}, {}}})", lambda, optics));
    // (the same OPD and the same interference arithmetic: equal to float rounding of λ's weights)
    CHECK(max_difference(mw.rgba, one.rgba) <= 1e-6);
  }
  const auto two = render_one(c, multi, fmt::format(R"({{"wavelength_points": [[0.1, 0.5, 0.7], [0.9, 0.5, 2.0]], {}}})", optics));
  CHECK(max_difference(two.rgba, render_one(c, single, fmt::format(R"({{"wavelength": 0.7, {}}})", optics)).rgba) > 1e-3);
  CHECK(max_difference(two.rgba, render_one(c, single, fmt::format(R"({{"wavelength": 2.0, {}}})", optics)).rgba) > 1e-3);
}

}  // namespace interfero::test
