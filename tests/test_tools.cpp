// The specimen slicer, focus+context lenses and the multi-wavelength field.
#include "render_helpers.hpp"
#include "test_support.hpp"

#include <interfero/optics/interference.hpp>
#include <interfero/reference/reference_opd.hpp>
#include <interfero/reference/composite_lenses.hpp>
#include <interfero/render/composite.hpp>
#include <interfero/app/phantom.hpp>

#include <cmath>

using namespace interfero;

namespace {

// Uniform value 1 but for one corner voxel at 0, so the data range (and f = delta_n at 1) is defined.
scene::Volume uniform_volume(int n) {
  auto v = scene::make_volume({n, n, n}, scene::VoxelType::F32);
  auto* p = reinterpret_cast<float*>(v.data.data());
  for (int i = 0; i < n * n * n; ++i) p[i] = i == 0 ? 0.0f : 1.0f;
  return v;
}

scene::Camera ortho_along(const glm::dvec3& n, const std::array<double, 3>& extent, double size) {
  scene::Camera c = scene::look_at({0, 0, 0}, n, std::abs(n.z) < 0.9 ? glm::dvec3(0, 0, 1) : glm::dvec3(0, 1, 0), 30);
  const glm::dvec3 centre(extent[0] / 2, extent[1] / 2, extent[2] / 2);
  c.projection = scene::Projection::Orthographic;
  c.position = centre - c.forward * 1000.0;
  c.ortho_width = c.ortho_height = size;
  return c;
}

}  // namespace

TEST_CASE("slicer: through a uniform volume the OPD is thickness x delta_n, axis-aligned and oblique", "[slicer][gpu]") {
  auto c = test::make_case(uniform_volume(32), 8, 8, 0.05);
  for (glm::dvec3 n : {glm::dvec3(0, 0, 1), glm::normalize(glm::dvec3(1, 2, 2)), glm::normalize(glm::dvec3(-3, 1, 0.5))}) {
    scene::SlicerSpec spec;
    spec.normal = n;
    spec.thickness = 10.0;
    spec.center = 1.5;
    c.frame.slab = scene::make_slab(spec, c.volume.extent()).take();
    c.frame.camera = ortho_along(c.frame.slab->normal, c.volume.extent(), 6.0);
    c.frame.step_voxels = 0.37;  // no segment boundary needs to meet the planes
    auto img = test::render_one(c, "pcvr", R"({"wavelength": 1, "modulation": 1})");
    double worst = 0;
    for (double d : test::channel(img, "opd")) worst = std::max(worst, std::abs(d - 10.0 * 0.05) / 0.5);
    INFO("normal (" << n.x << ", " << n.y << ", " << n.z << "): worst relative OPD error " << worst
                    << " (tolerance 1e-5, float precision)");
    CHECK(worst <= 1e-5);
  }
  REQUIRE_VALIDATION_CLEAN();
}

TEST_CASE("slicer: DVR and OPD of the slab match the references", "[slicer][gpu]") {
  auto c = test::make_case(app::make_phantom("smooth", 40).take(), 48, 36);
  scene::SlicerSpec spec;
  spec.rotation_deg = {20, 35, 0};
  spec.thickness = 8;
  spec.center = -3;
  c.frame.slab = scene::make_slab(spec, c.volume.extent()).take();
  c.frame.step_voxels = 0.25;
  auto dvr = test::render_one(c, "dvr");
  auto rs = test::reference_settings(c.frame);
  rs.slab = c.frame.slab;
  auto e = test::compare_rgba(dvr.rgba, optics::reference_dvr(c.volume, c.stats, c.tf, rs));
  INFO("DVR through the slab: max |error| " << e.max_abs << " (tolerance 1e-4)");
  CHECK(e.max_abs <= 1e-4);
  optics::ExactOpd exact(c.volume, c.stats, c.index_map);
  exact.set_slab(c.frame.slab);
  auto opd = test::render_one(c, "pcvr", R"({"wavelength": 1})");
  auto oe = test::compare_field(test::channel(opd, "opd"), exact.image(c.frame.camera, c.frame.width, c.frame.height));
  INFO("OPD through the slab: relative RMS error " << oe.rel_rms() << " (tolerance 1e-3)");
  CHECK(oe.ref_rms > 0);
  CHECK(oe.rel_rms() <= 1e-3);
  REQUIRE_VALIDATION_CLEAN();
}

TEST_CASE("slicer: the normal snaps to the nearest axis within the threshold", "[slicer]") {
  scene::SlicerSpec s;
  s.rotation_deg = {2, -1, 0};
  s.snap_deg = 3;
  auto n = scene::slicer_normal(s);
  CHECK(n == glm::dvec3(0, 0, 1));
  s.rotation_deg = {10, 0, 0};
  n = scene::slicer_normal(s);
  CHECK(n.z == Approx(std::cos(10 * 3.14159265358979 / 180)));
  s.rotation_deg = {90, 0, 0};
  CHECK(scene::slicer_normal(s) == glm::dvec3(0, -1, 0));
  s.thickness = 0;
  CHECK_FALSE(scene::make_slab(s, {1, 1, 1}).ok());
}

TEST_CASE("lenses: inside equals the standalone mode, outside the context, the rim falls monotonically",
          "[lens][gpu]") {
  auto c = test::make_case(app::make_phantom("cell", 40).take(), 96, 72);
  const std::string p = R"({"wavelength": 0.8, "modulation": 0.7})";
  auto standalone = test::render_one(c, "pcvr", p);
  auto context = test::render_one(c, "dvr");
  auto r = render::Renderer::create(test::gpu_context()).take();
  REQUIRE(r->set_volume(c.volume, c.stats).ok());
  r->set_index_map(c.index_map);
  REQUIRE(r->add_mode(*test::test_registry().load("dvr").value(), "{}").ok());
  const IfoRegion circle = render::circle_region(0.45, 0.5, 0.3, 0.05, 96, 72);
  const IfoRegion rect = render::rect_region(0.6, 0.1, 0.5, 0.4, 0.0);  // partly off screen, overlapping
  const IfoRegion zero = render::circle_region(0.2, 0.2, 0.0, 0.0, 96, 72);
  REQUIRE(r->add_mode(*test::test_registry().load("pcvr").value(), p, circle).ok());
  REQUIRE(r->add_mode(*test::test_registry().load("dicvr").value(), R"({"wavelength": 0.3})", rect).ok());
  REQUIRE(r->add_mode(*test::test_registry().load("pcvr").value(), p, zero).ok());
  auto images = r->render(c.frame).take();
  REQUIRE(images.size() == 4);
  CHECK(images[1].instance == "pcvr@lens1");
  CHECK(images[2].instance == "dicvr@lens2");
  CHECK(images[3].instance == "pcvr@lens3");
  // The lens instance equals the standalone render wherever its fringe filter saw the same
  // neighbours (two pixels inside the region's rectangle), to float rounding: the lens's cast is
  // another shader variant (it computes OPD only and takes the DVR colour from the context's cast).
  const auto rect_px = [&](const IfoRegion& g) {
    return std::array<int, 4>{int(std::floor(g.x0 * 96)), int(std::floor(g.y0 * 72)), int(std::ceil(g.x1 * 96)),
                              int(std::ceil(g.y1 * 72))};
  }(circle);
  size_t compared = 0;
  for (int y = rect_px[1] + 2; y < rect_px[3] - 2; ++y)
    for (int x = rect_px[0] + 2; x < rect_px[2] - 2; ++x) {
      if (render::lens_distance(circle, 96, 72, x + 0.5, y + 0.5) > 0) continue;  // the cast skips the corners
      const size_t i = 4 * (size_t(y) * 96 + x);
      for (int k = 0; k < 3; ++k) REQUIRE(images[1].rgba[i + k] == Approx(standalone.rgba[i + k]).margin(1e-5));
      ++compared;
    }
  CHECK(compared > 400);
  const auto comp = render::composite_lenses(images[0], {&images[1], &images[2], &images[3]});
  size_t inside = 0, outside = 0, later = 0;
  for (int y = 0; y < 72; ++y)
    for (int x = 0; x < 96; ++x) {
      const size_t i = size_t(y) * 96 + x;
      const double wc = render::lens_weight(circle, 96, 72, x + 0.5, y + 0.5);
      const double wr = render::lens_weight(rect, 96, 72, x + 0.5, y + 0.5);
      const double dc = render::lens_distance(circle, 96, 72, x + 0.5, y + 0.5);
      const double dr = render::lens_distance(rect, 96, 72, x + 0.5, y + 0.5);
      if (std::abs(dc) < 2 || std::abs(dr) < 2) continue;  // the outlines
      if (wr == 1.0) {  // the later lens wins where they overlap
        // (each image normalised by its own display range: [0, 1 + mu] for the interference modes)
        REQUIRE(comp[4 * i] == Approx(std::clamp(images[2].rgba[4 * i] / images[2].display_hi, 0.0f, 1.0f)).margin(1e-6));
        later += wc > 0;
      } else if (wc == 1.0) {
        REQUIRE(comp[4 * i] == Approx(std::clamp(standalone.rgba[4 * i] / standalone.display_hi, 0.0f, 1.0f)).margin(1e-6));
        ++inside;
      } else if (wc == 0.0 && wr == 0.0) {
        REQUIRE(comp[4 * i] == Approx(std::clamp(context.rgba[4 * i], 0.0f, 1.0f)).margin(1e-6));
        ++outside;
      }
    }
  CHECK(inside > 100);
  CHECK(outside > 100);
  CHECK(later > 0);
  // Across the rim the weight falls monotonically from 1 to 0.
  double last = 2.0;
  for (double t = 0.0; t <= 1.5; t += 0.01) {
    const double px = (0.45 * 96) + t * 0.3 * 72, w = render::lens_weight(circle, 96, 72, px, 0.5 * 72);
    REQUIRE(w <= last + 1e-12);
    last = w;
  }
  CHECK(render::lens_weight(circle, 96, 72, 0.45 * 96, 36) == 1.0);
  CHECK(last == 0.0);
  // A lens of zero size shows nothing.
  for (int y = 0; y < 72; ++y)
    for (int x = 0; x < 96; ++x) REQUIRE(render::lens_weight(zero, 96, 72, x + 0.5, y + 0.5) == 0.0);
  REQUIRE_VALIDATION_CLEAN();
}

TEST_CASE("the device's lens compositor equals composite_lenses, and reads back only what is asked", "[lens][gpu]") {
  auto c = test::make_case(app::make_phantom("cell", 40).take(), 96, 72);
  auto r = render::Renderer::create(test::gpu_context()).take();
  REQUIRE(r->set_volume(c.volume, c.stats).ok());
  r->set_index_map(c.index_map);
  const std::string p = R"({"wavelength": 0.8, "modulation": 0.7})";
  REQUIRE(r->add_mode(*test::test_registry().load("pcvr").value(), p).ok());
  REQUIRE(r->add_mode(*test::test_registry().load("dvr").value(), "{}", render::circle_region(0.45, 0.5, 0.3, 0.05, 96, 72)).ok());
  REQUIRE(r->add_mode(*test::test_registry().load("dicvr").value(), R"({"wavelength": 0.3})",
                      render::rect_region(0.6, 0.1, 0.5, 0.4, 0.0)).ok());
  REQUIRE(r->add_mode(*test::test_registry().load("pcvr").value(), p, render::circle_region(0.2, 0.2, 0.0, 0.0, 96, 72)).ok());
  render::FrameOutputs out;
  out.composite = true;
  out.read_composite = true;
  auto frame = r->render(c.frame, out).take();
  REQUIRE(frame.images.size() == 4);
  REQUIRE(frame.composite.size() == size_t(4) * 96 * 72);
  // The frame graph orders the passes by what they read and write: the four instances' casts share
  // only the volume, so fewer compute barriers are recorded than dispatches (one after every
  // dispatch before), and the synchronisation validation (INTERFERO_SYNC_VALIDATION=1, the quick
  // set) finds no hazard.
  const auto counts = r->counters();
  INFO("barriers " << counts.barriers_last_frame << ", of them compute " << counts.compute_barriers_last_frame
                   << "; dispatches " << counts.dispatches_last_frame);
  CHECK(counts.dispatches_last_frame >= 8);
  CHECK(counts.compute_barriers_last_frame + 3 <= counts.dispatches_last_frame);
  auto max_diff = [](const std::vector<float>& a, const std::vector<float>& b) {
    double d = 0;
    for (size_t i = 0; i < a.size(); ++i) d = std::max(d, double(std::abs(a[i] - b[i])));
    return d;
  };
  const auto ref = render::composite_lenses(frame.images[0], {&frame.images[1], &frame.images[2], &frame.images[3]});
  // Float on the device, double on the host: the same image to float rounding (lavapipe, 2026-12-18:
  // the measured maximum is in the note below).
  const double d0 = max_diff(frame.composite, ref);
  INFO("max |device - reference| " << d0);
  CHECK(d0 < 2e-5);
  // Display ranges given by the caller (the PNG auto-contrast) replace the modes' own.
  out.display_ranges = {{0.1f, 0.9f}, {0.0f, 0.5f}, {0.2f, 1.2f}, {0.0f, 1.0f}};
  frame = r->render(c.frame, out).take();
  auto ranged = frame.images;
  for (size_t i = 0; i < ranged.size(); ++i) {
    ranged[i].display_lo = out.display_ranges[i][0];
    ranged[i].display_hi = out.display_ranges[i][1];
  }
  const auto ref2 = render::composite_lenses(ranged[0], {&ranged[1], &ranged[2], &ranged[3]});
  CHECK(max_diff(frame.composite, ref2) < 2e-5);
  CHECK(max_diff(frame.composite, ref) > 1e-2);
  // The sRGB image the viewer presents is the same composite, encoded.
  gpu::Image* shown = r->composite_display();
  REQUIRE(shown);
  CHECK(shown->desc().format == VK_FORMAT_R8G8B8A8_UNORM);
  auto& ctx = test::gpu_context();
  auto buf = gpu::Buffer::create(ctx, size_t(4) * 96 * 72, VK_BUFFER_USAGE_TRANSFER_DST_BIT, true).take();
  REQUIRE(ctx.submit_and_wait([&](VkCommandBuffer cb) {
    shown->transition(cb, VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL);
    VkBufferImageCopy region{};
    region.imageSubresource = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 0, 1};
    region.imageExtent = {96, 72, 1};
    vkCmdCopyImageToBuffer(cb, shown->handle(), VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL, buf.handle(), 1, &region);
  }).ok());
  const auto* px = static_cast<const uint8_t*>(buf.mapped());
  int worst = 0;
  for (size_t i = 0; i < size_t(96) * 72; ++i)
    for (int k = 0; k < 3; ++k) {
      const double v = std::clamp(double(ref2[4 * i + k]), 0.0, 1.0);
      const double e = v <= 0.0031308 ? 12.92 * v : 1.055 * std::pow(v, 1 / 2.4) - 0.055;
      worst = std::max(worst, std::abs(int(px[4 * i + k]) - int(std::lround(255 * e))));
    }
  CHECK(worst <= 1);  // (the device may round or truncate a float to 8 bits)
  // Nothing but the composite and the scalars comes back when the images are not asked for.
  out.images = render::FrameOutputs::Images::None;
  out.display_ranges.clear();
  frame = r->render(c.frame, out).take();
  REQUIRE(frame.images.size() == 4);
  for (const auto& img : frame.images) {
    CHECK(img.rgba.empty());
    CHECK(img.extra.empty());
  }
  CHECK(max_diff(frame.composite, ref) < 2e-5);
  out.images = render::FrameOutputs::Images::FullFrame;
  frame = r->render(c.frame, out).take();
  CHECK(frame.images[0].rgba.size() == size_t(4) * 96 * 72);
  CHECK(frame.images[1].rgba.empty());
  // More lenses than the compositor takes: one clear error.
  for (int k = 0; k < 6; ++k)
    REQUIRE(r->add_mode(*test::test_registry().load("dvr").value(), "{}", render::circle_region(0.1 * k, 0.5, 0.1, 0, 96, 72)).ok());
  auto refused = r->render(c.frame, out);
  REQUIRE(!refused.ok());
  CHECK_THAT(refused.error().message, Catch::Contains("at most 8"));
  REQUIRE_VALIDATION_CLEAN();
}

TEST_CASE("the device's automatic display ranges are the luminance percentiles of each image over its region", "[lens][gpu]") {
  auto c = test::make_case(app::make_phantom("cell", 40).take(), 96, 72);
  auto r = render::Renderer::create(test::gpu_context()).take();
  REQUIRE(r->set_volume(c.volume, c.stats).ok());
  r->set_index_map(c.index_map);
  REQUIRE(r->add_mode(*test::test_registry().load("pcvr").value(), R"({"wavelength": 0.8, "modulation": 0.7})").ok());
  REQUIRE(r->add_mode(*test::test_registry().load("dvr").value(), "{}", render::circle_region(0.45, 0.5, 0.3, 0.05, 96, 72)).ok());
  REQUIRE(r->add_mode(*test::test_registry().load("dicvr").value(), R"({"wavelength": 0.3})",
                      render::rect_region(0.6, 0.1, 0.35, 0.4, 0.0)).ok());
  // (a lens of no size: nothing to take percentiles of, so its mode's own range)
  REQUIRE(r->add_mode(*test::test_registry().load("pcvr").value(), "{}", render::circle_region(0.2, 0.2, 0.0, 0.0, 96, 72)).ok());
  render::FrameOutputs out;
  out.composite = true;
  out.read_composite = true;
  out.auto_display_range = std::array<float, 2>{0.1f, 99.9f};
  auto frame = r->render(c.frame, out).take();
  REQUIRE(frame.display_ranges.size() == 4);
  // The CPU rule over the same samples: every second pixel each way of the region's box, a pixel
  // counted when its centre is inside the circle or the rectangle; the element at floor(p n).
  for (size_t k = 0; k < 3; ++k) {
    const auto& img = frame.images[k];
    const IfoRegion g = img.region;
    int x0 = 0, y0 = 0, x1 = 96, y1 = 72;
    if (g.kind != IFO_REGION_FULL) {
      x0 = std::clamp(int(std::floor(g.x0 * 96)), 0, 96), y0 = std::clamp(int(std::floor(g.y0 * 72)), 0, 72);
      x1 = std::clamp(int(std::ceil(g.x1 * 96)), 0, 96), y1 = std::clamp(int(std::ceil(g.y1 * 72)), 0, 72);
    }
    std::vector<float> lum;
    for (int y = y0; y < y1; y += 2)
      for (int x = x0; x < x1; x += 2) {
        const double cx = x + 0.5, cy = y + 0.5;
        if (g.kind == IFO_REGION_CIRCLE &&
            std::hypot(cx - 0.5 * (g.x0 + g.x1) * 96, cy - 0.5 * (g.y0 + g.y1) * 72) > 0.5 * (g.y1 - g.y0) * 72)
          continue;
        if (g.kind == IFO_REGION_RECT && (cx < g.x0 * 96 || cx > g.x1 * 96 || cy < g.y0 * 72 || cy > g.y1 * 72)) continue;
        const float* q = &img.rgba[4 * (size_t(y) * 96 + size_t(x))];
        lum.push_back(0.2126f * q[0] + 0.7152f * q[1] + 0.0722f * q[2]);
      }
    REQUIRE(lum.size() > 50);
    std::sort(lum.begin(), lum.end());
    const auto at = [&](float p) { return lum[std::min(lum.size() - 1, size_t(uint32_t(p * float(lum.size()))))]; };
    const float lo = at(0.1f / 100.0f), hi = at(99.9f / 100.0f);
    const double tol = 2.0 * (lum.back() - lum.front()) / (1024.0 * 1024.0) + 1e-6;
    INFO("image " << k << ": device " << frame.display_ranges[k][0] << ".." << frame.display_ranges[k][1] << ", CPU " << lo
                  << ".." << hi << " (tolerance " << tol << ")");
    CHECK(std::abs(frame.display_ranges[k][0] - lo) <= tol);
    CHECK(std::abs(frame.display_ranges[k][1] - hi) <= tol);
    CHECK(hi > lo);
  }
  CHECK(frame.display_ranges[3][0] == frame.images[3].display_lo);
  CHECK(frame.display_ranges[3][1] == frame.images[3].display_hi);
  // The composite is composite_lenses with those ranges.
  auto ranged = frame.images;
  for (size_t i = 0; i < ranged.size(); ++i) {
    ranged[i].display_lo = frame.display_ranges[i][0];
    ranged[i].display_hi = frame.display_ranges[i][1];
  }
  const auto ref = render::composite_lenses(ranged[0], {&ranged[1], &ranged[2], &ranged[3]});
  double d = 0;
  for (size_t i = 0; i < ref.size(); ++i) d = std::max(d, double(std::abs(frame.composite[i] - ref[i])));
  INFO("max |device - reference| " << d);
  CHECK(d < 2e-5);
  // And it differs from the modes' own ranges' composite (the contrast was stretched).
  out.auto_display_range.reset();
  const auto plain = r->render(c.frame, out).take();
  CHECK(plain.display_ranges.empty());
  double moved = 0;
  for (size_t i = 0; i < ref.size(); ++i) moved = std::max(moved, double(std::abs(frame.composite[i] - plain.composite[i])));
  CHECK(moved > 0.05);
  REQUIRE_VALIDATION_CLEAN();
}

TEST_CASE("multi-wavelength: the wavelength image equals the CPU evaluation of the weights", "[mw][gpu]") {
  auto c = test::make_case(app::make_phantom("blobs", 24).take(), 64, 48);
  auto img = test::render_one(c, "pcvr-mw", R"({"wavelength_points": [[0.1, 0.2, 2.0], [0.8, 0.9, 9.0], [0.5, 0.1, 4.0]]})");
  const auto gpu = test::channel(img, "wavelength");
  const auto cpu = optics::wavelength_field({{0.1 * 64, 0.2 * 48, 2.0}, {0.8 * 64, 0.9 * 48, 9.0}, {0.5 * 64, 0.1 * 48, 4.0}}, 64, 48);
  auto e = test::compare_field(gpu, cpu);
  INFO("wavelength field: max |error| " << e.max_abs << " (tolerance 1e-5 of lambda ~ 5)");
  CHECK(e.max_abs <= 5e-5);
  // One point: a constant lambda, and the same image as PCVR with that lambda.
  auto one = test::render_one(c, "pcvr-mw", R"({"wavelength_points": [[0.3, 0.3, 1.5]]})");
  for (double l : test::channel(one, "wavelength")) REQUIRE(l == Approx(1.5).epsilon(1e-6));
  auto plain = test::render_one(c, "pcvr", R"({"wavelength": 1.5})");
  auto d = test::compare_rgba(one.rgba, test::to_double(plain.rgba));
  CHECK(d.max_abs <= 1e-5);
  auto dic = test::render_one(c, "dicvr-mw", R"({"wavelength_points": [[0.5, 0.5, 0.4]]})");
  CHECK(test::channel(dic, "wavelength").size() == 64 * 48);
  // None is an error with a clear message.
  auto r = render::Renderer::create(test::gpu_context()).take();
  auto none = r->add_mode(*test::test_registry().load("pcvr-mw").value(), "{}");
  REQUIRE_FALSE(none.ok());
  CHECK_THAT(none.error().message, Catch::StartsWith("$.modes.pcvr-mw.wavelength_points: needs at least one control point"));
  CHECK_FALSE(r->add_mode(*test::test_registry().load("pcvr-mw").value(), R"({"wavelength_points": []})").ok());
  CHECK_FALSE(r->add_mode(*test::test_registry().load("dicvr-mw").value(), R"({"wavelength_points": [[0, 0, -1]]})").ok());
  REQUIRE_VALIDATION_CLEAN();
}

TEST_CASE("multi-wavelength: the whole interference image against an independent evaluation with lambda per pixel",
          "[mw][gpu]") {
  // Three control points, the device's own OPD and DVR, and the CPU interference with the CPU's
  // wavelength field (u = d / lambda(x), the fringe filter's differences included), filter off and on.
  auto c = test::make_case(app::make_phantom("blobs", 24).take(), 64, 48);
  const std::vector<std::array<double, 3>> pts = {{0.1 * 64, 0.2 * 48, 0.3}, {0.8 * 64, 0.9 * 48, 1.5}, {0.5 * 64, 0.1 * 48, 0.7}};
  const auto lambda = optics::wavelength_field(pts, 64, 48);
  auto dvr = test::render_one(c, "dvr");
  for (bool filter : {false, true}) {
    INFO("fringe filter " << filter);
    auto img = test::render_one(c, "pcvr-mw",
                                fmt::format(R"({{"wavelength_points": [[0.1, 0.2, 0.3], [0.8, 0.9, 1.5], [0.5, 0.1, 0.7]],
                                               "phase_rad": 0.9, "modulation": 0.6, "fringe_filter": {}}})",
                                            filter ? "true" : "false"));
    optics::InterferenceSettings s{1.0, 0.9, 0.6, filter, 1.0};
    const auto ref = optics::reference_interference(test::channel(img, "opd"), test::to_double(dvr.rgba), 64, 48, s, lambda);
    auto e = test::compare_rgba(img.rgba, ref);
    // Measured on lavapipe: 3.2e-7 (filter off) and 3.0e-7 (on), float rounding of u and the cosine.
    INFO("max |error| " << e.max_abs << " (tolerance 1e-5)");
    CHECK(e.max_abs <= 1e-5);
    // The same with one lambda for the whole image would be wrong: the test sees the field.
    const auto flat = optics::reference_interference(test::channel(img, "opd"), test::to_double(dvr.rgba), 64, 48, s,
                                                     std::vector<double>(64 * 48, 0.7));
    CHECK(test::compare_rgba(img.rgba, flat).max_abs > 1e-2);
  }
  REQUIRE_VALIDATION_CLEAN();
}

TEST_CASE("a lens mode's automatic wavelength is taken over the lens's own region", "[lens][gpu]") {
  auto c = test::make_case(app::make_phantom("cell", 40).take(), 96, 72);
  auto r = render::Renderer::create(test::gpu_context()).take();
  REQUIRE(r->set_volume(c.volume, c.stats).ok());
  r->set_index_map(c.index_map);
  const IfoRegion circle = render::circle_region(0.35, 0.45, 0.2, 0.0, 96, 72);
  REQUIRE(r->add_mode(*test::test_registry().load("pcvr").value(), R"({"wavelength": "auto"})", circle).ok());
  auto images = r->render(c.frame).take();
  const auto& img = images.front();
  const auto opd = test::channel(img, "opd");
  // The CPU rule over the same pixels: every second pixel of the rectangle, inside the circle.
  const int x0 = int(std::floor(circle.x0 * 96)), y0 = int(std::floor(circle.y0 * 72));
  const int x1 = int(std::ceil(circle.x1 * 96)), y1 = int(std::ceil(circle.y1 * 72));
  std::vector<double> v;
  for (int y = y0; y < y1; y += 2)
    for (int x = x0; x < x1; x += 2)
      if (render::lens_distance(circle, 96, 72, x + 0.5, y + 0.5) <= 0) v.push_back(opd[size_t(y) * 96 + x]);
  std::sort(v.begin(), v.end());
  const double cpu = 4.0 * (v[size_t(0.99 * v.size())] - v[size_t(0.01 * v.size())]);
  const double gpu = img.scalars.at("wavelength");
  INFO("lens auto wavelength: device " << gpu << ", CPU over the lens " << cpu << " (tolerance 1 %)");
  CHECK(std::abs(gpu - cpu) <= 0.01 * cpu);
  REQUIRE_VALIDATION_CLEAN();
}

TEST_CASE("two beams of unequal amplitude, and a DIC bias retardation per pixel's lambda, against an independent evaluation",
          "[mw][gpu]") {
  // The method's Eq. 2 with a phase ring's transmittance t: I = 2 (1 + t^2 + 2 t cos delta) / (1 + t)^2.
  // A bias retardation b sets phi = 2 pi b / lambda at each pixel's lambda: in the multi-wavelength
  // variant it differs from any fixed phi.
  auto c = test::make_case(app::make_phantom("blobs", 24).take(), 64, 48);
  auto dvr = test::render_one(c, "dvr");
  for (double t : {1.0, 0.5, 0.2, 0.0}) {
    INFO("amplitude ratio " << t);
    auto img = test::render_one(c, "pcvr", fmt::format(R"({{"wavelength": 0.6, "phase_rad": 1.2, "modulation": 0.7,
                                                           "amplitude_ratio": {}}})", t));
    optics::InterferenceSettings s{0.6, 1.2, 0.7, true, 1.0};
    s.amplitude_ratio = t;
    const auto ref = optics::reference_interference(test::channel(img, "opd"), test::to_double(dvr.rgba), 64, 48, s);
    const auto e = test::compare_rgba(img.rgba, ref);
    INFO("max |error| " << e.max_abs << " (tolerance 1e-5)");
    CHECK(e.max_abs <= 1e-5);
    // The contrast falls with t: the equal-beam form would be wrong below t = 1.
    s.amplitude_ratio = 1.0;
    if (t < 1.0) CHECK(test::compare_rgba(img.rgba, optics::reference_interference(test::channel(img, "opd"),
                                                                                    test::to_double(dvr.rgba), 64, 48, s))
                           .max_abs > 1e-2);
  }
  const std::vector<std::array<double, 3>> pts = {{0.1 * 64, 0.2 * 48, 0.3}, {0.8 * 64, 0.9 * 48, 1.5}, {0.5 * 64, 0.1 * 48, 0.7}};
  const auto lambda = optics::wavelength_field(pts, 64, 48);
  auto img = test::render_one(c, "dicvr-mw", R"({"wavelength_points": [[0.1, 0.2, 0.3], [0.8, 0.9, 1.5], [0.5, 0.1, 0.7]],
                                                 "bias_retardation": 0.12, "modulation": 1, "shear_voxels": 0.5})");
  optics::InterferenceSettings s{1.0, 0.0, 1.0, true, 1.0};
  s.bias_retardation = 0.12;
  const auto ref = optics::reference_interference(test::channel(img, "dopd"), {}, 64, 48, s, lambda);
  const auto e = test::compare_rgba(img.rgba, ref);
  INFO("DICVR-MW with a bias retardation of 0.12 length units: max |error| " << e.max_abs << " (tolerance 1e-5)");
  CHECK(e.max_abs <= 1e-5);
  // No single phi gives that image: the bias's phase changes with lambda over the screen.
  double best = 1e9;
  for (double phi = 0; phi < 6.3; phi += 0.05) {
    optics::InterferenceSettings f{1.0, phi, 1.0, true, 1.0};
    best = std::min(best, test::compare_rgba(img.rgba, optics::reference_interference(test::channel(img, "dopd"), {}, 64, 48, f, lambda)).max_abs);
  }
  INFO("the closest fixed phi is off by " << best);
  CHECK(best > 1e-2);
  // Both at once is a mistake, one line.
  auto r = render::Renderer::create(test::gpu_context()).take();
  auto both = r->add_mode(*test::test_registry().load("dicvr").value(), R"({"phase_rad": 1, "bias_retardation": 0.1})");
  REQUIRE_FALSE(both.ok());
  CHECK_THAT(both.error().message, Catch::Contains("not both"));
  REQUIRE_VALIDATION_CLEAN();
}
