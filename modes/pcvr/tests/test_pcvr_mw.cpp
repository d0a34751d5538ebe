// PCVR-MW (the PCVR mode class with the wavelength from screen control points): with one control
// point its wavelength is that point's everywhere, and its image is PCVR's at that wavelength; with
// two far apart the wavelength varies over the screen (the image is neither single wavelength's).
#include "render_helpers.hpp"
#include "test_support.hpp"

#include <interfero/scene/phantom.hpp>

#include <algorithm>
#include <cmath>

using namespace interfero;

namespace {
double max_difference(const std::vector<float>& a, const std::vector<float>& b) {
  REQUIRE(a.size() == b.size());
  double d = 0;
  for (size_t i = 0; i < a.size(); ++i) d = std::max(d, double(std::abs(a[i] - b[i])));
  return d;
}
}  // namespace

TEST_CASE("PCVR-MW: one control point is PCVR at its wavelength, two make the wavelength vary", "[pcvr][gpu]") {
  auto c = test::make_case(scene::make_phantom("cell", 48).take(), 64, 48);
  for (double lambda : {0.7, 2.0}) {
    INFO("lambda " << lambda);
    const auto mw = test::render_one(c, "pcvr-mw",
                                     fmt::format(R"({{"wavelength_points": [[0.5, 0.5, {}]], "phase_rad": 1.0, "modulation": 0.8}})", lambda));
    const auto one = test::render_one(c, "pcvr", fmt::format(R"({{"wavelength": {}, "phase_rad": 1.0, "modulation": 0.8}})", lambda));
    // (the same OPD and the same interference arithmetic: equal to float rounding of λ's weights)
    CHECK(max_difference(mw.rgba, one.rgba) <= 1e-6);
  }
  const auto two = test::render_one(c, "pcvr-mw", R"({"wavelength_points": [[0.1, 0.5, 0.7], [0.9, 0.5, 2.0]], "phase_rad": 1.0, "modulation": 0.8})");
  const auto at_a = test::render_one(c, "pcvr", R"({"wavelength": 0.7, "phase_rad": 1.0, "modulation": 0.8})");
  const auto at_b = test::render_one(c, "pcvr", R"({"wavelength": 2.0, "phase_rad": 1.0, "modulation": 0.8})");
  CHECK(max_difference(two.rgba, at_a.rgba) > 1e-3);
  CHECK(max_difference(two.rgba, at_b.rgba) > 1e-3);
  REQUIRE_VALIDATION_CLEAN();
}
