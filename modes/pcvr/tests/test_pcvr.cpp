// PCVR on lavapipe: the OPD channel against the exact line integral of the trilinear field
// (reference/src/reference_opd), the interference pass against its CPU reference, the stiff cases,
// and the frame graph's caching when only interference parameters change.
#include "render_helpers.hpp"
#include "test_support.hpp"

#include <interfero/optics/interference.hpp>
#include <interfero/reference/reference_opd.hpp>
#include <interfero/app/medium.hpp>
#include <interfero/app/phantom.hpp>

#include <algorithm>
#include <cmath>
#include <numbers>

using namespace interfero;

namespace {

std::string params(double wavelength, double phase, double mu, bool filter = false) {
  return fmt::format(R"({{"wavelength": {}, "phase_rad": {}, "modulation": {}, "fringe_filter": {}}})", wavelength, phase,
                     mu, filter ? "true" : "false");
}

std::vector<double> exact_opd(const test::RenderCase& c) {
  optics::ExactOpd ref(c.volume, c.stats, c.index_map);
  return ref.image(c.frame.camera, c.frame.width, c.frame.height);
}

}  // namespace

TEST_CASE("OPD: relative RMS error <= 1e-3 at step 1 voxel, second order as the step shrinks", "[pcvr][opd][gpu]") {
  auto c = test::make_case(app::make_phantom("smooth", 48).take(), 64, 48);
  const auto ref = exact_opd(c);
  std::vector<double> errors;
  for (double step : {2.0, 1.0, 0.5, 0.25}) {
    c.frame.step_voxels = step;
    auto img = test::render_one(c, "pcvr", params(1.0, 0.0, 1.0));
    auto e = test::compare_field(test::channel(img, "opd"), ref);
    INFO("step " << step << ": relative RMS error " << e.rel_rms() << ", max |error| " << e.max_abs
                 << " length units (reference RMS " << e.ref_rms << ")");
    CHECK(e.ref_rms > 0.1);
    errors.push_back(e.rel_rms());
  }
  // Halving the step should divide the error by about 4. The trilinear field's kinks at the voxel
  // centre planes make step 1 -> 0.5 pre-asymptotic (measured order 1.4 on lavapipe); below a
  // step of 0.25 the device's filtering floors the relative error near 7e-6 (step 0.125 gained
  // only order 0.5). The order is asserted over the sweep's steps 2 .. 0.25.
  const double o1 = std::log2(errors[0] / errors[1]), o2 = std::log2(errors[1] / errors[2]),
               o3 = std::log2(errors[2] / errors[3]), overall = std::log2(errors[0] / errors[3]) / 3.0;
  INFO("relative RMS errors at steps 2, 1, 0.5, 0.25: " << errors[0] << ", " << errors[1] << ", " << errors[2] << ", "
                                                            << errors[3] << "; observed orders " << o1 << ", " << o2
                                                            << ", " << o3 << "; overall " << overall);
  CHECK(errors[1] <= 1e-3);
  CHECK(o1 >= 1.7);
  CHECK(o3 >= 1.7);
  CHECK(overall >= 1.7);
  REQUIRE_VALIDATION_CLEAN();
}

TEST_CASE("OPD with an index map kinked inside cells against the exact integral (its adaptive path)", "[pcvr][opd][gpu]") {
  // f is 0 below 30 % of the range, then two slopes with a kink at 60 %: inside the smooth phantom's
  // cells, so the reference integrates across the kinks adaptively, and the midpoint rule is first
  // order on the segments a kink cuts.
  auto c = test::make_case(app::make_phantom("smooth", 48).take(), 64, 48);
  c.index_map = scene::IndexMap::create({{0.0, 0.0}, {0.3, 0.0}, {0.6, 0.02}, {1.0, 0.03}}).take();
  const auto ref = exact_opd(c);
  std::vector<double> errors;
  for (double step : {1.0, 0.5, 0.25}) {
    c.frame.step_voxels = step;
    auto img = test::render_one(c, "pcvr", params(1.0, 0.0, 1.0));
    auto e = test::compare_field(test::channel(img, "opd"), ref);
    INFO("step " << step << ": relative RMS error " << e.rel_rms() << ", max " << e.max_abs << " (reference RMS " << e.ref_rms << ")");
    CHECK(e.ref_rms > 0.05);
    errors.push_back(e.rel_rms());
  }
  INFO("relative RMS errors at steps 1, 0.5, 0.25: " << errors[0] << ", " << errors[1] << ", " << errors[2]);
  // Measured on lavapipe: 7.8e-4, 2.1e-4, 5.0e-5 (order 1.9 and 2.0: the segments a kink cuts are
  // too few to show their first order in the RMS). Asserted: order at least 1.3 a halving, and the
  // linear map's bound at step 1.
  CHECK(errors[1] <= 0.4 * errors[0]);
  CHECK(errors[2] <= 0.4 * errors[1]);
  CHECK(errors[0] <= 1e-3);
  REQUIRE_VALIDATION_CLEAN();
}

TEST_CASE("OPD matches the exact integral on the cell specimen, camera inside, face-parallel rays", "[pcvr][opd][gpu]") {
  auto c = test::make_case(app::make_phantom("cell", 40).take(), 48, 36);
  c.frame.step_voxels = 0.25;
  auto check = [&](const char* what) {
    auto img = test::render_one(c, "pcvr", params(1.0, 0.0, 0.5));
    auto e = test::compare_field(test::channel(img, "opd"), exact_opd(c));
    INFO(what << ": relative RMS error " << e.rel_rms() << " (tolerance 1e-2 at step 0.25 on a noisy specimen), max "
              << e.max_abs);
    CHECK(e.rel_rms() <= 1e-2);
    bool finite = true;
    for (float v : img.rgba) finite = finite && std::isfinite(v);
    CHECK(finite);
  };
  check("three-quarter view");
  const auto ext = c.volume.extent();
  c.frame.camera = scene::look_at({ext[0] * 0.5, ext[1] * 0.45, ext[2] * 0.5}, {ext[0], ext[1], ext[2] * 0.7}, {0, 0, 1}, 70);
  check("camera inside the volume");
  c.frame.camera = scene::axis_view(ext, "+y").take();
  c.frame.width = 40;
  c.frame.height = 40;
  check("+y axis view (rays parallel to four faces, pixel centres on voxel centres)");
  REQUIRE_VALIDATION_CLEAN();
}

TEST_CASE("the interference pass matches its CPU reference on the device's own OPD and DVR", "[pcvr][gpu]") {
  auto c = test::make_case(app::make_phantom("cell", 40).take(), 64, 48);
  for (bool filter : {false, true})
    for (double mu : {0.5, 1.0}) {
      const double lambda = 0.7, phase = 1.1;
      auto img = test::render_one(c, "pcvr", params(lambda, phase, mu, filter));
      auto dvr = test::render_one(c, "dvr");
      optics::InterferenceSettings s{lambda, phase, mu, filter, 1.0};
      auto ref = optics::reference_interference(test::channel(img, "opd"), mu < 1 ? test::to_double(dvr.rgba)
                                                                                  : std::vector<double>{},
                                                c.frame.width, c.frame.height, s);
      auto e = test::compare_rgba(img.rgba, ref);
      INFO("mu " << mu << ", filter " << filter << ": max |error| " << e.max_abs << " (tolerance 1e-4)");
      CHECK(e.max_abs <= 1e-4);
    }
  REQUIRE_VALIDATION_CLEAN();
}

TEST_CASE("stiff: d/lambda 1 to 1e4, the OPD's phase within 1e-3 fringe and the phase arithmetic within 2e-6", "[pcvr][stiff][gpu]") {
  // D linear along the rays (z), so the midpoint rule at step 0.5 integrates every segment exactly:
  // what is left is the float arithmetic along the ray (Kahan-compensated, carried out as two words)
  // and the phase (u = d / lambda from both words and lambda's own two in double, or float-float;
  // phi inside the range reduction). Measured on lavapipe at d/lambda 1, 1e2, 1e4: the OPD's phase
  // error 3.8e-8, 3.8e-6, 3.8e-4 fringe (midpoint; exact 2.3e-8 .. 2.3e-4: the float pieces' own
  // rounding, 2e-8..4e-8 of d), the phase arithmetic's intensity error at most 3.6e-7. The tolerances
  // fail without the range reduction (the cosine's argument ~6e4 rad in float), with d cut to one
  // float word, or without Kahan.
  auto v = scene::make_volume({8, 8, 256}, scene::VoxelType::F32);
  auto* p = reinterpret_cast<float*>(v.data.data());
  for (int z = 0; z < 256; ++z)
    for (int i = 0; i < 64; ++i) p[z * 64 + i] = float((z + 0.5) / 256.0 + 0.001 * (i % 8));
  auto c = test::make_case(std::move(v), 8, 8, 0.08);
  c.frame.camera = scene::axis_view(c.volume.extent(), "+z").take();
  c.frame.step_voxels = 0.5;
  const auto ref = exact_opd(c);
  double dmax = 0;
  for (double d : ref) dmax = std::max(dmax, d);
  for (const double order : {1.0, 1e2, 1e4}) {
  const double lambda = dmax / order;
  for (const auto integrator : {render::Integrator::Midpoint, render::Integrator::Exact}) {
    for (const bool float_float : {false, true}) {
      c.frame.integrator = integrator;
      const std::string what = std::string(integrator == render::Integrator::Exact ? "exact" : "midpoint") +
                               (float_float ? ", float-float phase" : ", double phase");
      for (const double phase : {0.0, 2.5}) {
        auto r = render::Renderer::create(test::gpu_context()).take();
        r->force_float_float(float_float);
        REQUIRE(r->set_volume(c.volume, c.stats).ok());
        r->set_index_map(c.index_map);
        REQUIRE(r->add_mode(*test::test_registry().load("pcvr").value(), params(lambda, phase, 1.0)).ok());
        auto imgs = r->render(c.frame);
        REQUIRE(imgs.ok());
        const auto& img = imgs->front();
        const auto opd = test::channel(img, "opd");
        double worst = 0, worst_i = 0, worst_exact_i = 0;
        for (size_t i = 0; i < ref.size(); ++i) {
          // The ray loop: the OPD (both words) against the exact integral, in fringes.
          worst = std::max(worst, std::abs(opd[i] - ref[i]) / lambda);
          // The phase arithmetic alone: I = 1 + cos(2 pi d/lambda + phi) at mu = 1 on the device's own
          // OPD, formed in double here.
          worst_i = std::max(worst_i, std::abs(img.rgba[4 * i] - (1.0 + std::cos(2 * std::numbers::pi * opd[i] / lambda + phase))));
          // And against the exact phase: the sum of both (2 pi times the OPD's error at most).
          worst_exact_i =
              std::max(worst_exact_i, std::abs(img.rgba[4 * i] - (1.0 + std::cos(2 * std::numbers::pi * ref[i] / lambda + phase))));
        }
        INFO(what << ", phi " << phase << ": max d/lambda " << dmax / lambda << "; worst phase error of the OPD " << worst
                  << " fringe (tolerance 1e-3); intensity error of the phase arithmetic " << worst_i
                  << " (tolerance 2e-6; measured at most 3.6e-7); against the exact phase " << worst_exact_i << " (tolerance 2 pi 1e-3)");
        CHECK(dmax / lambda >= 0.99 * order);
        CHECK(worst <= 1e-3);
        CHECK(worst_i <= 2e-6);
        CHECK(worst_exact_i <= 2 * std::numbers::pi * 1e-3);
      }
    }
  }
  }
  REQUIRE_VALIDATION_CLEAN();
}

TEST_CASE("fringes above Nyquist fade instead of aliasing", "[pcvr][stiff][gpu]") {
  // u = d/lambda linear across the image, slanted at 30 degrees, 0.75 cycles per pixel (1.5x Nyquist).
  const int n = 64;
  auto v = scene::make_volume({n, n, 4}, scene::VoxelType::F32);
  auto* p = reinterpret_cast<float*>(v.data.data());
  const double cx = std::cos(std::numbers::pi / 6), cy = std::sin(std::numbers::pi / 6);
  for (int z = 0; z < 4; ++z)
    for (int y = 0; y < n; ++y)
      for (int x = 0; x < n; ++x) p[(z * n + y) * n + x] = float(cx * (x + 0.5) + cy * (y + 0.5));
  auto c = test::make_case(std::move(v), n, n, 1.0);
  c.frame.camera = scene::axis_view(c.volume.extent(), "+z").take();
  // d = 4 * f(t), f = t, t = D / (D_max - D_min): |grad d| per pixel = 4 / (D_max - D_min).
  const double grad = 4.0 / (c.stats.max - c.stats.min);
  const double lambda = grad / 0.75;
  auto contrast = [&](const std::string& extra) {
    auto img = test::render_one(
        c, "pcvr", fmt::format(R"({{"wavelength": {}, "phase_rad": 0, "modulation": 1{}}})", lambda, extra));
    double lo = 1e30, hi = -1e30;
    for (int y = 4; y < n - 4; ++y)
      for (int x = 4; x < n - 4; ++x) {
        const double i = img.rgba[4 * (size_t(y) * n + x)];
        lo = std::min(lo, i);
        hi = std::max(hi, i);
      }
    return 0.5 * (hi - lo);  // the fringe amplitude: 1 when nothing attenuates it
  };
  const double unfiltered = contrast(R"(, "fringe_filter": false)");
  const double pixel_box = contrast("");
  const double two_pixel = contrast(R"(, "fringe_footprint_px": 2)");
  const double predicted = optics::sinc_held(0.75 * cx) * optics::sinc_held(0.75 * cy);
  INFO("contrast at 1.5x Nyquist: unfiltered " << unfiltered << ", pixel box (default) " << pixel_box << " (sinc product "
                                                << predicted << "), two-pixel box " << two_pixel);
  CHECK(unfiltered >= 0.95);
  // The pixel-box average is what a detector pixel records: at 1.5x Nyquist it keeps sinc(0.65)
  // sinc(0.375) = 0.34 of the contrast, not the <= 5 % the issue asks for; a two-pixel box does.
  CHECK(std::abs(pixel_box - predicted) <= 0.03);
  CHECK(two_pixel <= 0.05);
  REQUIRE_VALIDATION_CLEAN();
}

TEST_CASE("automatic wavelength: the OPD range spans lambda/4", "[pcvr][gpu]") {
  auto c = test::make_case(app::make_phantom("cell", 40).take(), 64, 48);
  auto img = test::render_one(c, "pcvr", R"({"wavelength": "auto"})");
  REQUIRE(img.scalars.count("wavelength") == 1);
  const double gpu = img.scalars.at("wavelength");
  const double cpu = optics::auto_wavelength(test::channel(img, "opd"), c.frame.width, c.frame.height, 2);
  INFO("auto wavelength: device " << gpu << ", CPU rule on the same OPD " << cpu << " (tolerance 1e-3)");
  CHECK(std::abs(gpu - cpu) <= 1e-3 * cpu);
  CHECK(gpu > 0);
  REQUIRE_VALIDATION_CLEAN();
}

TEST_CASE("automatic wavelength: a few gold beads do not squeeze the specimen's P1..P99 into a bin or two", "[pcvr][gpu]") {
  // The cell specimen as float, with three 2x2x2 beads at 1000x its maximum (gold fiducials): under
  // 1 % of the pixels see a bead, whose OPD is ~100x the specimen's, so the specimen's percentiles
  // lie in ~1 % of the OPD's full range: ten bins of a single 1024-bin histogram (an error of up to
  // 10 %), resolved by the second level to 1e-4 of the specimen's range.
  auto cell = app::make_phantom("cell", 40).take();
  auto v = scene::make_volume(cell.dims, scene::VoxelType::F32);
  auto* p = reinterpret_cast<float*>(v.data.data());
  double vmax = 0;
  for (uint64_t i = 0; i < v.voxel_count(); ++i) vmax = std::max(vmax, cell.value(i));
  for (uint64_t i = 0; i < v.voxel_count(); ++i) p[i] = float(cell.value(i));
  for (const auto& b : {std::array<int, 3>{10, 12, 14}, std::array<int, 3>{28, 20, 22}, std::array<int, 3>{18, 30, 8}})
    for (int z = 0; z < 2; ++z)
      for (int y = 0; y < 2; ++y)
        for (int x = 0; x < 2; ++x) p[(size_t(b[2] + z) * 40 + size_t(b[1] + y)) * 40 + size_t(b[0] + x)] = float(1000 * vmax);
  auto c = test::make_case(std::move(v), 64, 48);
  auto img = test::render_one(c, "pcvr", R"({"wavelength": "auto"})");
  const auto opd = test::channel(img, "opd");
  const double gpu = img.scalars.at("wavelength");
  const double cpu = optics::auto_wavelength(opd, c.frame.width, c.frame.height, 2);
  double full = 0;
  for (double d : opd) full = std::max(full, d);
  INFO("auto wavelength: device " << gpu << ", CPU rule " << cpu << "; the OPD's full range " << full
                                  << ", lambda/4 of it " << cpu / (4 * full));
  CHECK(cpu / 4 < 0.05 * full);  // the beads do dominate the range
  CHECK(std::abs(gpu - cpu) <= 1e-3 * cpu);
  REQUIRE_VALIDATION_CLEAN();
}

TEST_CASE("changing lambda, phi or mu re-runs only the interference pass, and mu = 1 drops the DVR channel", "[pcvr][graph][gpu]") {
  auto c = test::make_case(app::make_phantom("blobs", 24).take(), 32, 24);
  auto r = render::Renderer::create(test::gpu_context()).take();
  REQUIRE(r->set_volume(c.volume, c.stats).ok());
  r->set_index_map(c.index_map);
  auto mode = test::test_registry().load("pcvr").value();
  auto frame_with = [&](const std::string& p) {
    r->clear_modes();
    REQUIRE(r->add_mode(*mode, p).ok());
    REQUIRE(r->render(c.frame).ok());
  };
  auto& g = r->graph();
  const std::string cast = "raycast:ray.full";
  frame_with(params(0.5, 0.0, 0.5));
  CHECK(g.stats(cast).executed == 1);
  CHECK(g.stats("pcvr.interfere").executed == 1);
  // (a cast's outputs are named cast:identity#key)
  auto has_dvr = [](const std::vector<std::string>& names) {
    return std::any_of(names.begin(), names.end(),
                       [](const std::string& n) { return n.find(":org.interfero.dvr.color#") != std::string::npos; });
  };
  auto outs = g.outputs(cast);
  CHECK(has_dvr(outs));
  frame_with(params(0.7, 0.0, 0.5));  // lambda
  frame_with(params(0.7, 1.0, 0.5));  // phi
  frame_with(params(0.7, 1.0, 0.8));  // mu within (0, 1)
  CHECK(g.stats(cast).executed == 1);
  CHECK(g.stats("pcvr.interfere").executed == 4);
  frame_with(params(0.7, 1.0, 1.0));  // mu = 1: no DVR needed, the cast runs once without it
  outs = g.outputs(cast);
  CHECK_FALSE(has_dvr(outs));
  CHECK(g.stats(cast).executed == 2);
  frame_with(params(0.9, 1.0, 1.0));
  CHECK(g.stats(cast).executed == 2);
  frame_with(params(0.9, 1.0, 0.5));  // back below 1: the DVR channel returns, once
  CHECK(g.stats(cast).executed == 3);
  frame_with(params(0.3, 1.0, 0.5));
  CHECK(g.stats(cast).executed == 3);
  // The automatic wavelength is cached with the OPD it reads.
  frame_with(R"({"wavelength": "auto", "phase_rad": 0.2})");
  frame_with(R"({"wavelength": "auto", "phase_rad": 0.4})");
  CHECK(g.stats("pcvr.autorange").executed == 1);
  CHECK(g.stats(cast).executed == 3);
  REQUIRE_VALIDATION_CLEAN();
}

TEST_CASE("PCVR degenerate and extreme inputs", "[pcvr][stiff][gpu]") {
  auto load = test::test_registry().load("pcvr").value();
  auto r = render::Renderer::create(test::gpu_context()).take();
  auto bad = r->add_mode(*load, R"({"modulation": 1.5})");
  REQUIRE_FALSE(bad.ok());
  CHECK(bad.error().message == "$.modes.pcvr.modulation: must lie in [0, 1]");
  CHECK_FALSE(r->add_mode(*load, R"({"modulation": -0.1})").ok());
  CHECK_FALSE(r->add_mode(*load, R"({"wavelength": 0})").ok());
  CHECK_FALSE(r->add_mode(*load, R"({"wavelength": "blue"})").ok());

  // A constant volume: t = 0, f = 0, no OPD; the image is the background's interference.
  auto cv = scene::make_volume({6, 6, 6}, scene::VoxelType::F32);
  for (int i = 0; i < 216; ++i) reinterpret_cast<float*>(cv.data.data())[i] = 2.0f;
  auto c = test::make_case(std::move(cv), 16, 12);
  auto img = test::render_one(c, "pcvr", params(1.0, 0.5, 1.0));
  for (size_t i = 0; i < img.rgba.size(); i += 4) REQUIRE(img.rgba[i] == Approx(1.0 + std::cos(0.5)).margin(1e-6));

  // One slice, uniform: the OPD along +z is exactly f * one voxel.
  auto sv = scene::make_volume({4, 4, 1}, scene::VoxelType::F32);
  for (int i = 0; i < 16; ++i) reinterpret_cast<float*>(sv.data.data())[i] = i == 0 ? 0.0f : 1.0f;
  auto s = test::make_case(std::move(sv), 4, 4, 0.05);
  s.frame.camera = scene::axis_view(s.volume.extent(), "+z").take();
  auto simg = test::render_one(s, "pcvr", params(1.0, 0.0, 1.0));
  CHECK(test::channel(simg, "opd")[2 * 4 + 2] == Approx(0.05).epsilon(1e-6));

  // lambda tiny and huge: finite images; tiny fades to the mean (with the filter), huge is phase 0.
  auto b = test::make_case(app::make_phantom("blobs", 24).take(), 32, 24);
  auto tiny = test::render_one(b, "pcvr", R"({"wavelength": 1e-7, "modulation": 1, "phase_rad": 0})");
  auto huge = test::render_one(b, "pcvr", R"({"wavelength": 1e7, "modulation": 1, "phase_rad": 0})");
  bool finite = true;
  for (float x : tiny.rgba) finite = finite && std::isfinite(x);
  for (float x : huge.rgba) finite = finite && std::isfinite(x);
  CHECK(finite);
  const auto opd = test::channel(tiny, "opd");
  const size_t centre = size_t(12) * 32 + 16;
  REQUIRE(opd[centre] > 0);
  CHECK(tiny.rgba[4 * centre] == Approx(1.0).margin(1e-3));
  CHECK(huge.rgba[4 * centre] == Approx(2.0).margin(1e-3));
  REQUIRE_VALIDATION_CLEAN();
}

TEST_CASE("automatic phase: the specimen's OPD midpoint sits where the cosine is steepest", "[pcvr][gpu]") {
  // The index map referenced to the medium (the default): rays through the medium alone have an OPD of 0.
  auto c = test::make_case(app::make_phantom("cell", 40).take(), 64, 48);
  const auto medium = app::estimate_medium(c.volume, c.stats);
  REQUIRE(medium.usable);
  c.index_map = scene::IndexMap::linear(0.03, medium.level, c.stats.max, c.stats).take();
  auto img = test::render_one(c, "pcvr", R"({"wavelength": "auto", "phase_rad": "auto", "modulation": 1, "fringe_filter": false})");
  const auto opd = test::channel(img, "opd");
  const size_t medium_pixels = size_t(std::count(opd.begin(), opd.end(), 0.0));
  REQUIRE(img.scalars.count("phase_centre_opd") == 1);
  const double mid = img.scalars.at("phase_centre_opd"), lambda = img.scalars.at("wavelength");
  const double cpu = optics::auto_phase_midpoint(opd, c.frame.width, c.frame.height, 2);
  INFO("OPD midpoint of the specimen's pixels: device " << mid << ", CPU rule " << cpu << "; lambda " << lambda << "; "
                                                        << medium_pixels << " of " << opd.size() << " pixels at 0");
  CHECK(medium_pixels > opd.size() / 10);  // the medium is part of the frame and left out of the statistic
  CHECK(std::abs(mid - cpu) <= 1e-3 * cpu);
  CHECK(mid > 0);
  // The image is the interference reference at phi = pi/2 - 2 pi mid / lambda: 2 cos^2 = 1 at the midpoint.
  optics::InterferenceSettings s{lambda, std::numbers::pi / 2 - 2 * std::numbers::pi * mid / lambda, 1.0, false, 1.0};
  const auto ref = optics::reference_interference(opd, {}, c.frame.width, c.frame.height, s);
  const auto e = test::compare_rgba(img.rgba, ref);
  INFO("max |error| against the reference " << e.max_abs << " (tolerance 1e-4)");
  CHECK(e.max_abs <= 1e-4);
  // The phase in use, as the scalar a viewer shows: the same rule, reduced to (-3 pi/2, pi/2].
  REQUIRE(img.scalars.count("phase_rad") == 1);
  const double u = mid / lambda, phi = std::numbers::pi / 2 - 2 * std::numbers::pi * (u - std::floor(u));
  INFO("phase_rad " << img.scalars.at("phase_rad") << ", the rule " << phi);
  CHECK(img.scalars.at("phase_rad") == Approx(phi).margin(1e-5));
  // A given wavelength: the same rule at that wavelength.
  auto given = test::render_one(c, "pcvr", R"({"wavelength": 0.37, "phase_rad": "auto", "modulation": 1})");
  const double ug = given.scalars.at("phase_centre_opd") / 0.37;
  CHECK(given.scalars.at("phase_rad") == Approx(std::numbers::pi / 2 - 2 * std::numbers::pi * (ug - std::floor(ug))).margin(1e-5));
  CHECK(given.scalars.count("wavelength") == 0);
  REQUIRE_VALIDATION_CLEAN();
}

TEST_CASE("automatic phase, multi-wavelength: one phase at the points' reference wavelength, so the medium is one grey", "[pcvr][mw][gpu]") {
  auto c = test::make_case(app::make_phantom("cell", 40).take(), 64, 48);
  const auto medium = app::estimate_medium(c.volume, c.stats);
  REQUIRE(medium.usable);
  c.index_map = scene::IndexMap::linear(0.03, medium.level, c.stats.max, c.stats).take();
  auto img = test::render_one(c, "pcvr-mw",
                              R"({"wavelength_points": [[0.3, 0.35, 2.5], [0.7, 0.65, 10.0]], "phase_rad": "auto",
                                  "modulation": 1, "fringe_filter": false})");
  const auto opd = test::channel(img, "opd");
  // The medium (OPD 0): one intensity, wherever lambda is (once 2 cos^2(phi(x)/2) with phi at each
  // pixel's lambda: a dark halo around a control point).
  float lo = 1e30f, hi = -1e30f;
  size_t medium_pixels = 0;
  for (size_t i = 0; i < opd.size(); ++i)
    if (opd[i] == 0.0f) {
      lo = std::min(lo, img.rgba[4 * i]);
      hi = std::max(hi, img.rgba[4 * i]);
      ++medium_pixels;
    }
  REQUIRE(medium_pixels > opd.size() / 10);
  INFO("the medium's intensity over " << medium_pixels << " pixels: " << lo << " to " << hi);
  CHECK(hi - lo <= 1e-6f);
  // phi is the single-wavelength rule at the geometric mean of the points' lambda (5 here).
  REQUIRE(img.scalars.count("phase_rad") == 1);
  const double u = img.scalars.at("phase_centre_opd") / 5.0;
  const double phi = std::numbers::pi / 2 - 2 * std::numbers::pi * (u - std::floor(u));
  CHECK(img.scalars.at("phase_rad") == Approx(phi).margin(1e-5));
  CHECK(lo == Approx(2 * std::pow(std::cos(phi / 2), 2)).margin(1e-5));
  REQUIRE_VALIDATION_CLEAN();
}

TEST_CASE("automatic phase: refused where one pixel has no single wavelength, and a bad word is one error", "[pcvr]") {
  auto loaded = test::test_registry().load("pcvr");
  REQUIRE(loaded.ok());
  auto bad = loaded.value()->schema().validate(nlohmann::json::parse(R"({"phase_rad": "automatic"})"), "$.modes.pcvr");
  REQUIRE(!bad.ok());
  CHECK_THAT(bad.error().message, Catch::Contains("phase_rad"));
  auto c = test::make_case(app::make_phantom("cell", 24).take(), 16, 12);
  auto r = render::Renderer::create(test::gpu_context()).take();
  REQUIRE(r->set_volume(c.volume, c.stats).ok());
  auto white = r->add_mode(*loaded.value(), R"({"phase_rad": "auto", "spectrum": "D65", "nm_per_unit": 50})");
  REQUIRE(!white.ok());
  CHECK_THAT(white.error().message, Catch::Contains("one wavelength a pixel"));
}
