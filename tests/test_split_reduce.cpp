// The combine rules of a split render's partial states (render/split_reduce.hpp), and what a
// process of it reads of the volume, on the CPU.
#include <catch2/catch.hpp>

#include <interfero/render/occupancy.hpp>
#include <interfero/render/split_reduce.hpp>
#include <interfero/app/medium.hpp>
#include <interfero/scene/volume.hpp>

#include <algorithm>
#include <cmath>
#include <random>

using namespace interfero;
using render::PartialChannel;

namespace {
// Records of: direction, an OVER channel (4), a compensated SUM (1), a 2-float MAX, a 1-float MIN.
std::vector<PartialChannel> channels() {
  return {{IFO_COMBINE_OVER, 4, false, 4, nullptr},
          {IFO_COMBINE_SUM, 1, true, 4, nullptr},
          {IFO_COMBINE_MAX, 2, false, 4, nullptr},
          {IFO_COMBINE_MIN, 1, false, 1, nullptr}};
}
}  // namespace

TEST_CASE("partial states combine in each ray's order through the slabs", "[split]") {
  const auto ch = channels();
  REQUIRE(render::partial_record_size(ch) == 1 + 4 + 1 + 2 + 1);
  const double lower_slab[9] = {0, 0.3, 0.2, 0.1, 0.5, 10.0, 1.0, 7.0, -2.0};
  const double upper_slab[9] = {0, 0.04, 0.08, 0.12, 0.4, 0.25, 3.0, 5.0, 1.0};
  for (const double dir : {1.0, -1.0}) {
    double lo[9], hi[9];
    std::copy(lower_slab, lower_slab + 9, lo);
    std::copy(upper_slab, upper_slab + 9, hi);
    lo[0] = hi[0] = dir;
    render::combine_partial_records(ch, 0.999f, lo, hi, 1);
    // +1: the ray meets the lower slab first; -1: the upper one.
    const double* front = dir > 0 ? lower_slab : upper_slab;
    const double* back = dir > 0 ? upper_slab : lower_slab;
    INFO("direction " << dir);
    for (int j = 1; j <= 4; ++j) CHECK(hi[j] == Approx(front[j] + (1.0 - front[4]) * back[j]).epsilon(1e-15));
    CHECK(hi[5] == 10.25);
    CHECK(hi[6] == 3.0);
    CHECK(hi[7] == 7.0);
    CHECK(hi[8] == -2.0);
  }
}

TEST_CASE("a front slab that reached the termination alpha hides the slabs behind it", "[split]") {
  const auto ch = channels();
  double lo[9] = {1, 0.9, 0.9, 0.9, 0.9995, 0, 0, 0, 0};
  double hi[9] = {1, 0.5, 0.5, 0.5, 0.5, 0, 0, 0, 0};
  render::combine_partial_records(ch, 0.999f, lo, hi, 1);
  CHECK(hi[1] == 0.9);
  CHECK(hi[4] == 0.9995);
  // Below it, the back shows through what is left.
  double lo2[9] = {1, 0.9, 0.9, 0.9, 0.99, 0, 0, 0, 0};
  double hi2[9] = {1, 0.5, 0.5, 0.5, 0.5, 0, 0, 0, 0};
  render::combine_partial_records(ch, 0.999f, lo2, hi2, 1);
  CHECK(hi2[4] == Approx(0.995).epsilon(1e-15));
}

TEST_CASE("combining partial states associates, as an MPI reduction tree needs", "[split]") {
  const auto ch = channels();
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int trial = 0; trial < 200; ++trial) {
    double a[9], b[9], c[9];
    for (double* r : {a, b, c}) {
      r[0] = trial % 2 ? 1.0 : -1.0;
      const double alpha = u(rng);
      for (int j = 1; j <= 3; ++j) r[j] = alpha * u(rng);  // premultiplied
      r[4] = alpha;
      for (int j = 5; j < 9; ++j) r[j] = u(rng) * 100 - 50;
    }
    a[0] = b[0] = c[0];
    // (a b) c
    double ab[9], left[9];
    std::copy(b, b + 9, ab);
    render::combine_partial_records(ch, 1.0f, a, ab, 1);
    std::copy(c, c + 9, left);
    render::combine_partial_records(ch, 1.0f, ab, left, 1);
    // a (b c)
    double bc[9];
    std::copy(c, c + 9, bc);
    render::combine_partial_records(ch, 1.0f, b, bc, 1);
    render::combine_partial_records(ch, 1.0f, a, bc, 1);
    for (int j = 1; j < 9; ++j) CHECK(left[j] == Approx(bc[j]).margin(1e-12));
  }
}

TEST_CASE("one process's partial states come back as they were", "[split]") {
  // Compensated sum state (s, c, -, -) with s - c the sum: after the round trip through a double,
  // s - c is the same sum to double rounding (not float's).
  std::vector<float> comp = {1.0f, -1e-9f, 0, 0, 3.0f, 2e-8f, 0, 0};
  std::vector<float> over = {0.1f, 0.2f, 0.3f, 0.4f, 0, 0, 0, 0.5f};
  const double sum0 = double(comp[0]) - double(comp[1]), sum1 = double(comp[4]) - double(comp[5]);
  std::vector<PartialChannel> ch = {{IFO_COMBINE_SUM, 1, true, 4, &comp}, {IFO_COMBINE_OVER, 4, false, 4, &over}};
  const std::vector<float> over0 = over;
  const uint64_t sent = render::reduce_partial_states(Collective::single(), ch, 2, {0, 0, 2, 1}, {1, -1}, 0.999f);
  CHECK(sent == 0);
  CHECK(double(comp[0]) - double(comp[1]) == Approx(sum0).epsilon(1e-15));
  CHECK(double(comp[4]) - double(comp[5]) == Approx(sum1).epsilon(1e-15));
  CHECK(over == over0);
}

TEST_CASE("a process's whole-volume passes read only its own slab", "[split]") {
  // Slices [16, 32) of 40 are this process's: the statistics and the medium read only those, the
  // empty-space grid also the slice either side (its cells' footprints, where 1e30 lies); everything
  // else is -1e30, so a pass that strays shows it.
  auto v = scene::make_volume({16, 16, 40}, scene::VoxelType::F32);
  auto* p = reinterpret_cast<float*>(v.data.data());
  for (int64_t z = 0; z < 40; ++z)
    for (int64_t i = 0; i < 256; ++i)
      p[z * 256 + i] = z < 15 || z >= 33 ? -1e30f : z == 15 || z == 32 ? 1e30f : float(z + (i % 7));
  v.share = scene::Volume::Share{16, 32, &Collective::single()};
  const auto st = scene::compute_stats(v);
  CHECK(st.min == 16.0);
  CHECK(st.max == 31.0 + 6.0);
  const auto m = app::estimate_medium(v, st);
  CHECK(std::isfinite(m.level));
  CHECK(m.median >= 16.0);
  CHECK(m.median <= 37.0);
  const auto g = render::value_ranges_voxels(v, [](double x) { return float(std::clamp(x / 64.0, 0.0, 1.0)); });
  // The slab's cells: z cells 2 and 3, each footprint reaching one slice beyond (the 1e30 halo at
  // the slab's faces clamps to 1 there).
  REQUIRE(g.cells[2] == 5);
  for (int64_t cz = 0; cz < 5; ++cz)
    for (int64_t c = 0; c < 4; ++c) {
      const size_t i = size_t((cz * 2 + c / 2) * 2 + c % 2);
      INFO("cell z " << cz);
      if (cz == 2 || cz == 3) {
        CHECK(g.lo[i] == Approx(double(std::max<int64_t>(16, cz * 8 - 1)) / 64.0));  // footprint: a slice beyond
        CHECK(g.hi[i] == 1.0f);
      } else if (cz == 1 || cz == 4) {
        // A neighbour's cell: the part of its footprint in the slabs's slices (the other process
        // merges the rest), never the -1e30 beyond.
        CHECK(g.lo[i] >= 0.25f);
      } else {
        CHECK(g.lo[i] == 1.0f);  // untouched: an empty range
        CHECK(g.hi[i] == 0.0f);
      }
    }
}
