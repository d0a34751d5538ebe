// Empty-space skipping: exact (every channel equal to the loop that samples everything), cells
// classified from the footprint's value range (its rebuild cost is in `interfero bench`).
#include "render_helpers.hpp"
#include "test_support.hpp"

#include <interfero/app/framing.hpp>
#include <interfero/app/phantom.hpp>
#include <interfero/render/occupancy.hpp>
#include <interfero/scene/camera.hpp>

#include <algorithm>
#include <cmath>

#include <glm/glm.hpp>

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

TEST_CASE("the empty cells' distance field is the chessboard distance to the nearest occupied cell", "[occupancy]") {
  // Random grids, against the definition: min over cells with a bit of the mask of the largest
  // axis difference, capped at 255. Bit 1 only counts for mask 2.
  uint32_t seed = 12345;
  auto next = [&]() { return seed = seed * 1664525u + 1013904223u; };
  for (const auto& n : {std::array<int64_t, 3>{7, 5, 3}, std::array<int64_t, 3>{1, 9, 4}, std::array<int64_t, 3>{12, 11, 10}}) {
    for (int density : {2, 30, 200}) {
      std::vector<uint8_t> occ(size_t(n[0] * n[1] * n[2]));
      for (auto& b : occ) b = (next() >> 8) % 1000 < uint32_t(density) ? uint8_t(1u + ((next() >> 9) & 1u)) : 0;
      for (uint8_t mask : {uint8_t(1), uint8_t(2), uint8_t(3)}) {
        const auto d = render::empty_distance(occ, n, mask);
        REQUIRE(d.size() == occ.size());
        int wrong = 0;
        for (int64_t z = 0; z < n[2]; ++z)
          for (int64_t y = 0; y < n[1]; ++y)
            for (int64_t x = 0; x < n[0]; ++x) {
              int64_t best = 255;
              for (int64_t qz = 0; qz < n[2]; ++qz)
                for (int64_t qy = 0; qy < n[1]; ++qy)
                  for (int64_t qx = 0; qx < n[0]; ++qx)
                    if (occ[size_t(qx + n[0] * (qy + n[1] * qz))] & mask)
                      best = std::min(best, std::max({std::abs(qx - x), std::abs(qy - y), std::abs(qz - z)}));
              wrong += d[size_t(x + n[0] * (y + n[1] * z))] != best;
            }
        INFO("grid " << n[0] << "x" << n[1] << "x" << n[2] << ", density " << density << "/1000, mask " << int(mask));
        CHECK(wrong == 0);
      }
    }
  }
}

TEST_CASE("empty-space skipping changes no channel: uint16 cell specimen, default transfer function", "[occupancy][gpu]") {
  // uint16 data (R16_UNORM): the value ranges must use the texel the filter reads, q / 65535.
  auto c = test::make_case(app::make_phantom("cell", 64).take(), 96, 72);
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
  auto c = test::make_case(app::make_phantom("blobs", 64).take(), 96, 72);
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

TEST_CASE("the occupied extent is the cells a full-frame mode's channels can add to, and the fitted orbit frames it",
          "[occupancy][gpu]") {
  // A ball of radius 6 voxels off-centre in an empty 64^3 box; DVR sees t > 0.1 only.
  scene::Volume v = scene::make_volume({64, 64, 64}, scene::VoxelType::F32);
  auto* f = reinterpret_cast<float*>(v.data.data());
  const glm::dvec3 ball(18.5, 20.5, 44.5);
  for (int64_t z = 0; z < 64; ++z)
    for (int64_t y = 0; y < 64; ++y)
      for (int64_t x = 0; x < 64; ++x)
        f[(z * 64 + y) * 64 + x] = glm::length(glm::dvec3(x + 0.5, y + 0.5, z + 0.5) - ball) < 6.0 ? 1.0f : 0.0f;
  // Two noise spikes far from it (a medium's): occupied cells, but not the specimen to frame.
  f[(2 * 64 + 60) * 64 + 60] = 1.0f;
  f[(60 * 64 + 60) * 64 + 3] = 1.0f;
  auto c = test::make_case(std::move(v), 160, 120);
  c.tf = scene::TransferFunction::create({{0.0, {1, 1, 1, 0}}, {0.1, {1, 1, 1, 0}}, {1.0, {1, 1, 1, 0.5}}}).take();
  auto r = render::Renderer::create(test::gpu_context()).take();
  REQUIRE(r->set_volume(c.volume, c.stats).ok());
  r->set_transfer_function(c.tf);
  r->set_index_map(c.index_map);
  REQUIRE(r->add_mode(*test::test_registry().load("dvr").value(), "{}").ok());
  auto cells = r->occupied_cells(c.frame);
  REQUIRE(cells.ok());
  const auto occ = app::occupied_extent(*cells);
  REQUIRE(occ.has_value());
  const auto& o = *occ;
  INFO("occupied [" << o.lo.x << ", " << o.hi.x << "] x [" << o.lo.y << ", " << o.hi.y << "] x [" << o.lo.z << ", "
                    << o.hi.z << "], " << o.corners.size() << " hull corners");
  // The ball spans [12.5, 24.5] x [14.5, 26.5] x [38.5, 50.5]: cells of 8 voxels, with the footprint's
  // one voxel beyond each face, give [8, 32] x [8, 32] x [32, 56].
  CHECK(o.lo == glm::dvec3(8, 8, 32));
  CHECK(o.hi == glm::dvec3(32, 32, 56));
  CHECK(!o.corners.empty());
  CHECK(o.left_out >= 2);  // the spikes' cells (a voxel on a cell's face occupies its neighbour too)

  // Fitted at the frame's angles with a 5 % margin: the ball fills the frame without touching its edge.
  const double aspect = double(c.frame.width) / c.frame.height;
  const auto fit = scene::fit_orbit(o.corners, 0.5 * (o.lo + o.hi), 45, 30, 30, aspect, 0.05);
  c.frame.camera = scene::orbit_camera(fit, 45, 30, 30, aspect, scene::Projection::Perspective, 200);
  auto images = r->render(c.frame);
  REQUIRE(images.ok());
  const auto& img = images->front();
  int x0 = img.width, x1 = -1, y0 = img.height, y1 = -1;
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x)
      if (img.rgba[4 * (size_t(y) * img.width + x) + 3] > 0.01f) x0 = std::min(x0, x), x1 = std::max(x1, x), y0 = std::min(y0, y), y1 = std::max(y1, y);
  INFO("the ball's pixels: x " << x0 << ".." << x1 << ", y " << y0 << ".." << y1 << " of " << img.width << "x" << img.height);
  REQUIRE(x1 >= 0);
  // The cells' hull is twice the ball's width here (a 12-voxel ball in 24-voxel cells' hull: the grid's
  // granularity is 8 voxels), so the ball fills about 0.37 of the height, the hull 0.95; the box's
  // sphere (orbit_camera) would show the ball at 0.11 of the height.
  CHECK(y1 - y0 + 1 > 0.3 * img.height);
  CHECK(x0 > 0);
  CHECK(y0 > 0);
  CHECK(x1 < img.width - 1);
  CHECK(y1 < img.height - 1);
  REQUIRE_VALIDATION_CLEAN();
}

TEST_CASE("a fitted orbit puts every point inside the frame, the nearest on the margin, at any later angle the same distance",
          "[camera]") {
  std::vector<glm::dvec3> pts;
  for (int k = 0; k < 8; ++k) pts.push_back({(k & 1) ? 30.0 : 10.0, (k & 2) ? 25.0 : 5.0, (k & 4) ? 12.0 : 2.0});
  const glm::dvec3 centre(20, 15, 7);
  for (const auto proj : {scene::Projection::Perspective, scene::Projection::Orthographic}) {
    const auto fit = scene::fit_orbit(pts, centre, 45, 30, 30, 4.0 / 3.0, 0.05);
    const auto cam = scene::orbit_camera(fit, 45, 30, 30, 4.0 / 3.0, proj, 100);
    // Each point's normalised image position in [-1, 1]^2 (x right, y down).
    double worst = 0;
    for (const auto& p : pts) {
      const glm::dvec3 q = p - cam.position;
      double u, w;
      if (proj == scene::Projection::Perspective) {
        const double ty = std::tan(15.0 * 3.14159265358979323846 / 180.0);
        const double z = glm::dot(q, cam.forward);
        REQUIRE(z > 0);
        u = glm::dot(q, cam.right) / z / (ty * 4.0 / 3.0);
        w = glm::dot(q, cam.down) / z / ty;
      } else {
        u = glm::dot(q, cam.right) / (0.5 * cam.ortho_width);
        w = glm::dot(q, cam.down) / (0.5 * cam.ortho_height);
      }
      worst = std::max({worst, std::abs(u), std::abs(w)});
    }
    INFO((proj == scene::Projection::Perspective ? "perspective" : "orthographic") << ": the outermost point at " << worst);
    CHECK(worst == Approx(0.95).margin(1e-9));
  }
  const auto fit = scene::fit_orbit(pts, centre, 45, 30, 30, 4.0 / 3.0, 0.05);
  const auto a = scene::orbit_camera(fit, 45, 30, 30, 4.0 / 3.0, scene::Projection::Perspective, 100);
  const auto b = scene::orbit_camera(fit, 170, 30, 30, 4.0 / 3.0, scene::Projection::Perspective, 100);
  CHECK(glm::length(a.position - centre) == Approx(fit.distance));
  CHECK(glm::length(b.position - centre) == Approx(fit.distance));
}
