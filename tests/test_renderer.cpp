// The renderer's frame graph on the device: a mode's unread pass is culled, a re-render with
// nothing changed casts no rays, a camera move re-casts, and exceptions stay inside the plugin.
#include "render_helpers.hpp"
#include "test_support.hpp"

#include <interfero/app/phantom.hpp>

#include <spdlog/sinks/ringbuffer_sink.h>
#include <spdlog/spdlog.h>

#include <set>

using namespace interfero;

namespace {
std::unique_ptr<render::Renderer> make_renderer(const scene::Volume& v, const scene::VolumeStats& st) {
  auto r = render::Renderer::create(test::gpu_context()).take();
  REQUIRE(r->set_volume(v, st).ok());
  return r;
}
}  // namespace

TEST_CASE("a mode's own passes run, its unread pass is culled, unchanged frames are cached", "[graph][gpu]") {
  auto v = app::make_phantom("blobs", 24).take();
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
  auto v = app::make_phantom("blobs", 16).take();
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
  auto v = app::make_phantom("blobs", 8).take();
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
  auto v = app::make_phantom("blobs", 8).take();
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
  auto u16 = app::make_phantom("cell", 48).take();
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

// What the device refuses (its memory: here the context's limit, refused as a driver refuses) is an
// error value wherever it happens — the renderer's creation, the volume's upload, a frame's images,
// a streamed brick's slot inside the ray cast — and the renderer goes on once memory is there.
TEST_CASE("device memory refused at any allocation is one error value, and the renderer recovers", "[renderer][gpu]") {
  gpu::ContextOptions o;
  o.validation = true;
  auto made = gpu::Context::create(o);
  REQUIRE(made.ok());
  gpu::Context& ctx = *made.value();
  auto refused = [](const Error& e) {
    INFO(e.message);
    CHECK(e.kind == ErrorKind::Internal);
    CHECK_THAT(e.message, Catch::Contains("out of device memory"));
  };
  // The renderer's own uniform ring (1 MiB).
  ctx.set_memory_limit(ctx.memory_in_use() + (256 << 10));
  {
    auto r = render::Renderer::create(ctx);
    REQUIRE_FALSE(r.ok());
    refused(r.error());
  }
  ctx.set_memory_limit(0);

  auto v = app::make_phantom("blobs", 24).take();
  auto st = scene::sanitize_volume(v, scene::NonFinitePolicy::Error, "blobs").take();
  auto dvr = test::test_registry().load("dvr");
  REQUIRE(dvr.ok());
  render::FrameSettings f;
  f.width = 48;
  f.height = 36;
  f.camera = scene::orbit_camera(v.extent(), 45, 30, 30);
  auto renderer = [&](const render::BrickBudget& budget) {
    auto r = render::Renderer::create(ctx).take();
    r->set_brick_budget(budget);
    return r;
  };

  // The volume's upload, then a frame too large for what is left; the frame the renderer could
  // render before it still renders, the same.
  auto a = renderer({});
  ctx.set_memory_limit(ctx.memory_in_use() + 4096);
  Status up = a->set_volume(v, st);
  REQUIRE_FALSE(up.ok());
  refused(up.error());
  ctx.set_memory_limit(0);
  REQUIRE(a->set_volume(v, st).ok());
  REQUIRE(a->add_mode(*dvr.value(), "{}").ok());
  auto small = a->render(f);
  REQUIRE(small.ok());
  ctx.set_memory_limit(ctx.memory_in_use() + (64 << 10));
  // (the frame that fits allocates nothing more: it renders under the limit, again and again)
  for (int i = 0; i < 3; ++i) REQUIRE(a->render(f).ok());
  render::FrameSettings big = f;
  big.width = 400;
  big.height = 300;
  auto too_big = a->render(big);
  REQUIRE_FALSE(too_big.ok());
  refused(too_big.error());
  f.camera = scene::orbit_camera(v.extent(), 46, 30, 30);
  auto moved = a->render(f);
  REQUIRE(moved.ok());
  f.camera = scene::orbit_camera(v.extent(), 45, 30, 30);
  auto again = a->render(f);
  REQUIRE(again.ok());
  CHECK(again->front().rgba == small->front().rgba);
  ctx.set_memory_limit(0);
  REQUIRE(a->render(big).ok());

  // A streamed volume (4 bricks through 2 slots) whose frame is refused at every allocation in
  // turn: the limit rises 2 KiB an attempt from what the volume holds, so each site fails once —
  // the frame's images, the brick slots and staging made inside the ray cast, the read-back.
  const render::BrickBudget streamed{8000, 14000};
  auto b = renderer(streamed);
  REQUIRE(b->set_volume(v, st).ok());
  REQUIRE(b->device_plan()->streamed);
  REQUIRE(b->add_mode(*dvr.value(), "{}").ok());
  const uint64_t base = ctx.memory_in_use();
  std::set<std::string> reasons;
  int attempts = 0;
  Result<render::Frame> frame = internal_error("not yet");
  for (; attempts < 400; ++attempts) {
    ctx.set_memory_limit(base + uint64_t(attempts) * 2048);
    frame = b->render(f, {});
    if (frame.ok()) break;
    refused(frame.error());
    const std::string& m = frame.error().message;
    reasons.insert(m.substr(m.find(" for ") + 5, m.find(" would") - m.find(" for ") - 5));
  }
  ctx.set_memory_limit(0);
  REQUIRE(frame.ok());
  std::string seen;
  for (const auto& r : reasons) seen += r + "; ";
  INFO("refused allocations: " << seen << " in " << attempts << " attempts");
  CHECK(reasons.size() >= 3);
  // (a brick slot is the one 3D image: "a 24x24x7 image"; the frame's are "…x1")
  CHECK(std::any_of(reasons.begin(), reasons.end(), [](const std::string& r) {
    return r.find("image") != std::string::npos && r.find("x1 image") == std::string::npos;
  }));
  CHECK(reasons.count("a buffer") == 1);
  // What it rendered after all that is what a renderer that was never refused renders.
  auto c = renderer(streamed);
  REQUIRE(c->set_volume(v, st).ok());
  REQUIRE(c->add_mode(*dvr.value(), "{}").ok());
  auto clean = c->render(f);
  REQUIRE(clean.ok());
  CHECK(frame->images.front().rgba == clean->front().rgba);
  CHECK(ctx.validation_message_count() == 0);
}
