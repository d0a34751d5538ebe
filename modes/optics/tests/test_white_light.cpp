// White-light interference colours (optics/white_light.hpp): the CIE tables against the standard's
// white points, the Michel-Levy chart's landmarks in the CPU sum (double), and the device's pass
// against that sum on the device's own OPD.
#include "render_helpers.hpp"
#include "test_support.hpp"

#include <interfero/optics/white_light.hpp>
#include <interfero/app/phantom.hpp>

#include <algorithm>
#include <cmath>

using namespace interfero;

TEST_CASE("white light: the CIE tables give the illuminants' white points", "[white]") {
  // CIE 15: D65 x = 0.31272, y = 0.32903 (5 nm, 380-780 nm); A x = 0.44757, y = 0.40745.
  for (const auto& [il, x0, y0] : {std::tuple{optics::Illuminant::D65, 0.31272, 0.32903},
                                   std::tuple{optics::Illuminant::A, 0.44757, 0.40745}}) {
    const auto xyz = optics::illuminant_xyz(il);
    const double s = xyz[0] + xyz[1] + xyz[2];
    INFO("x " << xyz[0] / s << " y " << xyz[1] / s);
    CHECK(xyz[1] == Approx(1.0).epsilon(1e-12));
    CHECK(std::abs(xyz[0] / s - x0) <= 2e-4);
    CHECK(std::abs(xyz[1] / s - y0) <= 2e-4);
  }
  // D65's own white is sRGB white: I = 1 at every wavelength gives (1, 1, 1).
  optics::WhiteLightSettings s;
  s.amplitude_ratio = 0.0;  // (no interference: I = 2 at every wavelength)
  const auto c = optics::white_light_colour(0.0, s);
  for (double v : c) CHECK(v == Approx(2.0).epsilon(2e-3));
}

TEST_CASE("white light between crossed polars: the Michel-Levy chart's landmarks", "[white]") {
  optics::WhiteLightSettings s;
  s.crossed = true;
  auto at = [&](double nm) { return optics::white_light_colour(nm, s); };
  auto luminance = [](const std::array<double, 3>& c) { return 0.2126 * c[0] + 0.7152 * c[1] + 0.0722 * c[2]; };
  auto chroma = [](const std::array<double, 3>& c) {
    return *std::max_element(c.begin(), c.end()) - *std::min_element(c.begin(), c.end());
  };
  // Measured (linear sRGB, D65): 0 nm black; 100 nm lavender grey (0.22 0.30 0.42); 250 nm first-order
  // white (0.89 0.99 0.97, Y 0.97); 400 nm yellow (0.89 0.54 0.08); 550 nm the sensitive tint (0.14
  // -0.01 0.44, Y 0.05); 800 nm second-order green (0.55 1.02 0.40); 1500 nm third-order pink (1.25 0.38
  // 0.62); 5000 nm high-order white (0.48 0.51 0.50).
  for (double v : at(0.0)) CHECK(std::abs(v) < 1e-12);
  const auto grey = at(100.0), white = at(250.0), yellow = at(400.0), tint = at(550.0), green = at(800.0), high = at(5000.0);
  CHECK(luminance(grey) < 0.4);
  CHECK(grey[2] > grey[0]);  // the first-order grey is bluish (lavender)
  CHECK(luminance(white) > 0.9);
  CHECK(chroma(white) < 0.15);
  CHECK(yellow[0] > 0.8);
  CHECK(yellow[2] < 0.2);
  CHECK(yellow[1] > yellow[2]);
  CHECK(luminance(tint) < 0.1);  // the sensitive tint: green is gone, red and blue remain
  CHECK(tint[0] > 5 * std::abs(tint[1]));
  CHECK(tint[2] > 5 * std::abs(tint[1]));
  CHECK(green[1] > green[0]);
  CHECK(green[1] > green[2]);
  CHECK(chroma(high) < 0.05);  // higher orders fade to a pastel, then white: the mean of sin^2
  CHECK(std::abs(luminance(high) - 0.5) < 0.02);
}

TEST_CASE("white light: the device's interference pass against the CPU sum on the device's OPD", "[white][gpu]") {
  auto c = test::make_case(app::make_phantom("cell", 40).take(), 64, 48);
  for (const bool crossed : {true, false})
    for (const bool filter : {false, true})
      for (const char* illuminant : {"D65", "A"}) {
        const std::string params = fmt::format(
            R"({{"spectrum": "{}", "nm_per_unit": 300, "crossed_polars": {}, "fringe_filter": {}, "modulation": 1,
                "amplitude_ratio": 0.8, "phase_rad": 1.0}})",
            illuminant, crossed ? "true" : "false", filter ? "true" : "false");
        auto img = test::render_one(c, "pcvr", params);
        optics::WhiteLightSettings s;
        s.illuminant = std::string(illuminant) == "A" ? optics::Illuminant::A : optics::Illuminant::D65;
        s.nm_per_unit = 300;
        s.crossed = crossed;
        s.amplitude_ratio = 0.8;
        s.phase_rad = 1.0;
        const auto ref = optics::reference_white_interference(test::channel(img, "opd"), {}, 64, 48, 1.0, filter ? 1.0 : 0.0, s);
        const auto e = test::compare_rgba(img.rgba, ref);
        INFO(illuminant << (crossed ? ", crossed polars" : ", two beams (t 0.8, phi 1)") << (filter ? ", fringe filter" : "")
                        << ": max |error| " << e.max_abs << " (tolerance 1e-5; measured 3.6e-7 to 1.7e-6)");
        CHECK(e.max_abs <= 1e-5);
      }
  // White light needs a physical scale, and takes no wavelength.
  auto r = render::Renderer::create(test::gpu_context()).take();
  auto mode = test::test_registry().load("pcvr").value();
  auto no_scale = r->add_mode(*mode, R"({"spectrum": "D65"})");
  REQUIRE_FALSE(no_scale.ok());
  CHECK_THAT(no_scale.error().message, Catch::Contains("nm_per_unit"));
  auto both = r->add_mode(*mode, R"({"spectrum": "A", "nm_per_unit": 10, "wavelength": 1})");
  REQUIRE_FALSE(both.ok());
  CHECK_THAT(both.error().message, Catch::Contains("give nm_per_unit instead"));
  REQUIRE_VALIDATION_CLEAN();
}
