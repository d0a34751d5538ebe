// PCVR-MW (the PCVR mode class with the wavelength from screen control points) against PCVR:
// one control point is PCVR at its wavelength everywhere; two far apart make the wavelength vary
// over the screen (test::check_multi_wavelength states the tolerances).
#include "render_helpers.hpp"
#include "test_support.hpp"

#include <interfero/app/phantom.hpp>

using namespace interfero;

TEST_CASE("PCVR-MW: one control point is PCVR at its wavelength, two make the wavelength vary", "[pcvr][gpu]") {
  const auto c = test::make_case(app::make_phantom("cell", 48).take(), 64, 48);
  test::check_multi_wavelength(c, "pcvr-mw", "pcvr");
  REQUIRE_VALIDATION_CLEAN();
}
