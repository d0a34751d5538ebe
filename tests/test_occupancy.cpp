// Empty-space skipping: exact (every channel equal to the loop that samples everything), cells
// classified from the footprint's value range (its rebuild cost is in `interfero bench`).
#include "render_helpers.hpp"
#include "test_support.hpp"

#include <interfero/render/occupancy.hpp>
#include <interfero/scene/phantom.hpp>

#include <cmath>

using namespace interfero;

namespace {

using Channels = test::ThreeChannels;

Channels render_all(const test::RenderCase& c) { return test::render_dvr_pcvr_dicvr(c); }

}  // namespace

TEST_CASE("value ranges cover each cell's trilinear footprint", "[occupancy]") {
  // One hot voxel on the first face of cell 2: cell 1's samples near that face read it too.
  constexpr int64_t C = render::ValueRangeGrid::kCell;
  std::vector<float> t(size_t(5 * C * 4 * 4), 0.0f);
  t[size_t(2 * C)] = 1.0f;
  auto g = render::value_ranges_f32(t, {5 * C, 4, 4}, 1.0, 0.0);
  REQUIRE(g.cells == std::array<int64_t, 3>{5, 1, 1});
  CHECK(g.hi[0] == 0.0f);
  CHECK(g.hi[1] == 1.0f);
  CHECK(g.hi[2] == 1.0f);
  CHECK(g.hi[3] == 0.0f);
  // The empty maps of a peer-style transfer function's opacity (0 up to t = 0.1; bit 0) and of its
  // index map (f = 0 there too; bit 1), as the DVR and OPD channels declare them.
  const std::vector<std::vector<IfoMapPoint>> maps = {{{0.0f, 0.0f}, {0.1f, 0.0f}, {1.0f, 0.2f}},
                                                      {{0.0f, 0.0f}, {0.1f, 0.0f}, {1.0f, 0.03f}}};
  g.hi[3] = 0.1f;  // exactly at the kink: the 1e-6 margin reaches past it, so occupied
  auto occ = render::classify_cells(g, maps);
  CHECK(occ[1] == 3);
  CHECK(occ[3] == 3);
  g.hi[3] = 0.09f;
  occ = render::classify_cells(g, maps);
  CHECK(occ[3] == 0);
  CHECK(occ[0] == 0);
}

TEST_CASE("empty-space skipping changes no channel: uint16 cell specimen, default transfer function", "[occupancy][gpu]") {
  // uint16 data (R16_UNORM): the value ranges must use the texel the filter reads, q / 65535.
  auto c = test::make_case(scene::make_phantom("cell", 64).take(), 96, 72);
  c.tf = scene::TransferFunction::default_tf();
  c.frame.skip_empty = false;
  const Channels full = render_all(c);
  c.frame.skip_empty = true;
  const Channels skipped = render_all(c);
  const auto d = test::compare_rgba(skipped.dvr, test::to_double(full.dvr));
  INFO("DVR max |diff| " << d.max_abs);
  CHECK(d.max_abs <= 1e-6);
  CHECK(test::compare_field(skipped.opd, full.opd).max_abs <= 1e-6);
}

TEST_CASE("empty-space skipping changes no channel", "[occupancy][gpu]") {
  // The peer's phantom and transfer function: most of the box is noise below t = 0.1.
  auto c = test::make_case(scene::make_phantom("blobs", 64).take(), 96, 72);
  c.tf = scene::TransferFunction::create({{0.0, {0.1, 0.2, 1.0, 0}}, {0.1, {0.1, 0.2, 1.0, 0}},
                                          {1.0, {1.0, 0.9, 0.3, 0.2}}}).take();
  c.index_map = scene::IndexMap::create({{0.0, 0.0}, {0.1, 0.0}, {1.0, 0.03}}).take();
  for (const auto& [az, el] : {std::pair{45.0, 30.0}, std::pair{110.0, -20.0}}) {
    c.frame.camera = scene::orbit_camera(c.volume.extent(), az, el, 30);
    c.frame.skip_empty = false;
    const Channels full = render_all(c);
    c.frame.skip_empty = true;
    const Channels skipped = render_all(c);
    const auto d = test::compare_rgba(skipped.dvr, test::to_double(full.dvr));
    const auto eo = test::compare_field(skipped.opd, full.opd);
    const auto ed = test::compare_field(skipped.dopd, full.dopd);
    INFO("azimuth " << az << ": DVR max |diff| " << d.max_abs << ", OPD " << eo.max_abs << ", dOPD " << ed.max_abs);
    // Skipped samples add exactly zero; what remains is float noise of the order of 1 ulp.
    CHECK(d.max_abs <= 1e-6);
    CHECK(eo.max_abs <= 1e-6);
    CHECK(ed.max_abs <= 1e-6);
  }
}
