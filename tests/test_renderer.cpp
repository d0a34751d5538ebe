// The renderer's frame graph on the device: a mode's unread pass is culled, a re-render with
// nothing changed casts no rays, a camera move re-casts, and exceptions stay inside the plugin.
#include "render_helpers.hpp"
#include "test_support.hpp"

#include <interfero/scene/phantom.hpp>

#include <spdlog/sinks/ringbuffer_sink.h>
#include <spdlog/spdlog.h>

using namespace interfero;

namespace {
std::unique_ptr<render::Renderer> make_renderer(const scene::Volume& v, const scene::VolumeStats& st) {
  auto r = render::Renderer::create(test::gpu_context()).take();
  REQUIRE(r->set_volume(v, st).ok());
  return r;
}
}  // namespace

TEST_CASE("a mode's own passes run, its unread pass is culled, unchanged frames are cached", "[graph][gpu]") {
  auto v = scene::make_phantom("blobs", 24).take();
  auto st = scene::sanitize_volume(v, scene::NonFinitePolicy::Error, "blobs").take();
  auto r = make_renderer(v, st);
  auto mode = test::test_registry().load("culltest");
  REQUIRE(mode.ok());
  REQUIRE(r->add_mode(*mode.value(), R"({"gain": 0.5})").ok());
  render::FrameSettings f;
  f.width = 32;
  f.height = 24;
  f.camera = scene::orbit_camera(v.extent(), 45, 30, 30);

  auto first = r->render(f);
  REQUIRE(first.ok());
  auto& g = r->graph();
  CHECK(g.stats("raycast:ray.full").executed == 1);
  CHECK(g.stats("culltest.invert").executed == 1);
  CHECK(g.stats("culltest.unused").executed == 0);
  CHECK(g.stats("culltest.unused").culled == 1);
  // The mode's pass really ran on the device: background pixels are 0.5 * (1 - 0).
  CHECK(first->front().rgba[0] == Approx(0.5f));

  auto second = r->render(f);
  REQUIRE(second.ok());
  CHECK(g.stats("raycast:ray.full").executed == 1);
  CHECK(g.stats("raycast:ray.full").cached == 1);
  CHECK(g.stats("culltest.invert").executed == 1);
  CHECK(second->front().rgba == first->front().rgba);

  f.camera = scene::orbit_camera(v.extent(), 46, 30, 30);
  REQUIRE(r->render(f).ok());
  CHECK(g.stats("raycast:ray.full").executed == 2);
  CHECK(g.stats("culltest.invert").executed == 2);

  // A new transfer function is an input change: the rays are cast again. (The DVR channel carries
  // the function in its parameters, so setting the same function again changes nothing.)
  r->set_transfer_function(scene::TransferFunction::default_tf());
  REQUIRE(r->render(f).ok());
  CHECK(g.stats("raycast:ray.full").executed == 2);
  auto pts = scene::TransferFunction::default_tf().points();
  pts.back().rgba[0] *= 0.5;
  r->set_transfer_function(scene::TransferFunction::create(pts).take());
  REQUIRE(r->render(f).ok());
  CHECK(g.stats("raycast:ray.full").executed == 3);
  REQUIRE_VALIDATION_CLEAN();
}

TEST_CASE("two modes asking for the same channel share one ray-cast pass", "[graph][gpu]") {
  auto v = scene::make_phantom("blobs", 16).take();
  auto st = scene::sanitize_volume(v, scene::NonFinitePolicy::Error, "blobs").take();
  auto r = make_renderer(v, st);
  REQUIRE(r->add_mode(*test::test_registry().load("dvr").value(), "{}").ok());
  REQUIRE(r->add_mode(*test::test_registry().load("culltest").value(), "{}").ok());
  render::FrameSettings f;
  f.width = 16;
  f.height = 16;
  f.camera = scene::orbit_camera(v.extent(), 45, 30, 30);
  auto images = r->render(f);
  REQUIRE(images.ok());
  REQUIRE(images->size() == 2);
  CHECK(r->graph().order().size() == 2);  // one raycast + invert
  CHECK(r->graph().stats("raycast:ray.full").executed == 1);
  // culltest(gain 1) is exactly 1 - dvr colour.
  const auto& dvr = (*images)[0].rgba;
  const auto& inv = (*images)[1].rgba;
  for (size_t i = 0; i < dvr.size(); i += 4) REQUIRE(inv[i] == Approx(1.0f - dvr[i]).margin(1e-6));
  REQUIRE_VALIDATION_CLEAN();
}

TEST_CASE("mode parameter errors name the JSON path, and exceptions never cross the boundary", "[plugin][gpu]") {
  auto v = scene::make_phantom("blobs", 8).take();
  auto st = scene::sanitize_volume(v, scene::NonFinitePolicy::Error, "blobs").take();
  auto r = make_renderer(v, st);
  auto mode = test::test_registry().load("culltest").value();
  auto bad = r->add_mode(*mode, R"({"gain": -1})");
  REQUIRE_FALSE(bad.ok());
  CHECK(bad.error().kind == ErrorKind::Input);
  CHECK(bad.error().message == "$.modes.culltest.gain: must not be negative");
  auto unknown = r->add_mode(*mode, R"({"gian": 1})");
  REQUIRE_FALSE(unknown.ok());
  CHECK(unknown.error().message == "$.modes.culltest.gian: unknown parameter");
  auto thrown = r->add_mode(*mode, R"({"throw_in_create": true})");
  REQUIRE_FALSE(thrown.ok());
  CHECK(thrown.error().kind == ErrorKind::Internal);
  CHECK_THAT(thrown.error().message, Catch::Contains("culltest was asked to throw"));
  auto dvr_extra = r->add_mode(*test::test_registry().load("dvr").value(), R"({"opacity": 2})");
  REQUIRE_FALSE(dvr_extra.ok());
  CHECK(dvr_extra.error().message == "$.modes.dvr.opacity: unknown parameter");
  REQUIRE_VALIDATION_CLEAN();
}

TEST_CASE("a request the host refuses is logged, and its reason reaches the mode, and an input mistake stays an input error", "[plugin][gpu]") {
  auto v = scene::make_phantom("blobs", 8).take();
  auto st = scene::sanitize_volume(v, scene::NonFinitePolicy::Error, "blobs").take();
  auto mode = test::test_registry().load("culltest").value();
  auto sink = std::make_shared<spdlog::sinks::ringbuffer_sink_mt>(16);
  spdlog::default_logger()->sinks().push_back(sink);
  struct Restore {
    std::shared_ptr<spdlog::sinks::sink> s;
    ~Restore() { std::erase(spdlog::default_logger()->sinks(), s); }
  } restore{sink};
  render::FrameSettings f;
  f.width = 16;
  f.height = 16;
  f.camera = scene::orbit_camera(v.extent(), 30, 20, 30);
  struct Case {
    const char* refuse;
    ErrorKind kind;
    const char* call;
    const char* reason;
  };
  for (const Case& c : {Case{"channel", ErrorKind::Input, "request_cast", "a non-finite shear"},
                        Case{"malformed-channel", ErrorKind::Internal, "request_cast",
                             "channel org.interfero.test.bad: an \"over\" channel composites (rgb * a, a): its state is 4 floats, not 1"},
                        Case{"pass", ErrorKind::Internal, "add_pass", "pass empty has 0 inputs and 0 outputs"},
                        Case{"output", ErrorKind::Internal, "set_output", "its colour resource is handle 0x0"}}) {
    INFO(c.refuse);
    auto r = make_renderer(v, st);
    REQUIRE(r->add_mode(*mode, fmt::format(R"({{"refuse": "{}"}})", c.refuse)).ok());
    auto img = r->render(f);
    REQUIRE_FALSE(img.ok());
    CHECK(img.error().kind == c.kind);
    // ABI 2: the host's reason comes back to the mode, which reports it in its own error.
    CHECK_THAT(img.error().message, Catch::Contains("mode culltest: the host refused") && Catch::Contains(c.reason));
    const auto lines = sink->last_formatted();
    REQUIRE_FALSE(lines.empty());
    CHECK_THAT(lines.back(), Catch::Contains(std::string("mode culltest: ") + c.call + " refused: " + c.reason));
  }
  REQUIRE_VALIDATION_CLEAN();
}

TEST_CASE("integer data as R32F holds the texels R16 reads: every channel the same, and bricks too", "[renderer][gpu]") {
  // uint16 (the cell) and uint8 data: R32F texels float(q / 65535) and float(q * 257 / 65535) are
  // what R16_UNORM's read gives, so only the filter's float arithmetic may differ.
  auto u16 = scene::make_phantom("cell", 48).take();
  auto u8 = scene::make_volume(u16.dims, scene::VoxelType::U8);
  for (uint64_t i = 0; i < u16.voxel_count(); ++i) reinterpret_cast<uint8_t*>(u8.data.data())[i] = uint8_t(u16.value(i) / 257.0);
  for (auto* v : {&u16, &u8}) {
    auto c = test::make_case(*v, 64, 48);
    render::BrickBudget r16, r32;
    r32.integers_as_float = true;
    const auto a = test::render_dvr_pcvr_dicvr(c, r16), b = test::render_dvr_pcvr_dicvr(c, r32);
    render::BrickBudget bricks = r32;
    bricks.max_brick_bytes = c.volume.voxel_count() * 4 / 3;  // three bricks of float texels
    const auto d = test::render_dvr_pcvr_dicvr(c, bricks);
    const auto e_dvr = test::compare_rgba(b.dvr, test::to_double(a.dvr));
    const auto e_opd = test::compare_field(b.opd, a.opd), e_dopd = test::compare_field(b.dopd, a.dopd);
    const auto e_bricks = test::compare_field(d.opd, a.opd);
    INFO(scene::voxel_type_name(v->type) << ": DVR max |diff| " << e_dvr.max_abs << ", OPD " << e_opd.max_abs << ", dOPD "
                                         << e_dopd.max_abs << ", OPD on " << d.bricks << " bricks " << e_bricks.max_abs
                                         << " (OPD RMS " << e_opd.ref_rms << ")");
    CHECK(e_opd.ref_rms > 0.1);
    CHECK(d.bricks >= 2);
    CHECK(e_dvr.max_abs <= 1e-6);
    CHECK(e_opd.max_abs <= 1e-5 * std::max(1.0, e_opd.ref_rms));
    CHECK(e_dopd.max_abs <= 1e-5 * std::max(1.0, e_opd.ref_rms));
    CHECK(e_bricks.max_abs <= 1e-5 * std::max(1.0, e_opd.ref_rms));
  }
}
