// Volume sanity (decided once for every mode) and the bundled phantoms.
#include "test_support.hpp"

#include <interfero/render/volume_texture.hpp>
#include <interfero/app/phantom.hpp>
#include <interfero/scene/volume.hpp>

#include <cmath>
#include <cstring>
#include <limits>

using namespace interfero;
using scene::NonFinitePolicy;

namespace {
scene::Volume float_volume(std::array<int64_t, 3> dims, float value) {
  auto v = scene::make_volume(dims, scene::VoxelType::F32);
  auto* p = reinterpret_cast<float*>(v.data.data());
  for (uint64_t i = 0; i < v.voxel_count(); ++i) p[i] = value;
  return v;
}
}  // namespace

TEST_CASE("non-finite voxels are an error naming their count, or replaced on request", "[volume]") {
  auto v = float_volume({4, 4, 4}, 1.0f);
  auto* p = reinterpret_cast<float*>(v.data.data());
  p[3] = std::numeric_limits<float>::quiet_NaN();
  p[10] = std::numeric_limits<float>::infinity();
  p[11] = -std::numeric_limits<float>::infinity();
  p[12] = 2.0f;
  auto err = scene::sanitize_volume(v, NonFinitePolicy::Error, "test.nrrd");
  REQUIRE_FALSE(err.ok());
  CHECK_THAT(err.error().message, Catch::Contains("3 of 64 voxels are NaN or infinite"));
  CHECK_THAT(err.error().message, Catch::Contains("test.nrrd"));

  auto ok = scene::sanitize_volume(v, NonFinitePolicy::Zero, "test.nrrd");
  REQUIRE(ok.ok());
  CHECK(ok->nonfinite == 0);
  CHECK(p[3] == 0.0f);
  CHECK(p[10] == 0.0f);
  CHECK(ok->min == 0.0);
  CHECK(ok->max == 2.0);
}

TEST_CASE("a constant volume normalises to 0 without dividing by zero", "[volume]") {
  auto v = float_volume({3, 3, 3}, 5.0f);
  auto st = scene::sanitize_volume(v, NonFinitePolicy::Error, "c");
  REQUIRE(st.ok());
  CHECK(st->min == 5.0);
  CHECK(st->max == 5.0);
  auto n = render::normalisation(v, *st);
  CHECK(n.scale == 0.0);
  CHECK(n.offset == 0.0);
  CHECK(std::isfinite(n.scale));
}

TEST_CASE("empty and badly spaced volumes are errors", "[volume]") {
  scene::Volume empty;
  auto e = scene::sanitize_volume(empty, NonFinitePolicy::Error, "e");
  REQUIRE_FALSE(e.ok());
  CHECK_THAT(e.error().message, Catch::Contains("the volume is empty"));

  auto zero_z = scene::make_volume({4, 4, 0}, scene::VoxelType::U8);
  CHECK_FALSE(scene::sanitize_volume(zero_z, NonFinitePolicy::Error, "z").ok());

  auto v = float_volume({2, 2, 2}, 1.0f);
  v.spacing = {1, 0, 1};
  auto s = scene::sanitize_volume(v, NonFinitePolicy::Error, "s");
  REQUIRE_FALSE(s.ok());
  CHECK_THAT(s.error().message, Catch::Contains("spacing along y"));

  auto short_data = float_volume({2, 2, 2}, 1.0f);
  short_data.data.resize(7);
  CHECK_FALSE(scene::sanitize_volume(short_data, NonFinitePolicy::Error, "d").ok());
}

TEST_CASE("statistics are exact on known data", "[volume]") {
  auto v = scene::make_volume({4, 1, 1}, scene::VoxelType::U16);
  const uint16_t vals[4] = {0, 100, 200, 300};
  std::memcpy(v.data.data(), vals, sizeof vals);
  auto st = scene::compute_stats(v);
  CHECK(st.min == 0);
  CHECK(st.max == 300);
  CHECK(st.mean == Approx(150.0).epsilon(1e-12));
  CHECK(st.std == Approx(std::sqrt(12500.0)).epsilon(1e-12));
}

TEST_CASE("the value histogram counts the normalised values, strided on large volumes", "[volume]") {
  auto v = scene::make_volume({4, 1, 1}, scene::VoxelType::U16);
  const uint16_t vals[4] = {0, 100, 200, 300};
  std::memcpy(v.data.data(), vals, sizeof vals);
  const auto st = scene::compute_stats(v);
  // t = 0, 1/3, 2/3, 1 in three bins [0,1/3) [1/3,2/3) [2/3,1]: 1, 1, 2.
  CHECK(scene::value_histogram(v, st, 3) == std::vector<uint64_t>{1, 1, 2});
  // A stride of 2 (at most 2 samples) reads voxels 0 and 2.
  CHECK(scene::value_histogram(v, st, 3, 2) == std::vector<uint64_t>{1, 0, 1});
  // NaN left out; a constant volume in bin 0.
  auto f = float_volume({3, 1, 1}, 5.0f);
  reinterpret_cast<float*>(f.data.data())[1] = std::numeric_limits<float>::quiet_NaN();
  scene::VolumeStats cst;
  cst.min = cst.max = 5.0;
  CHECK(scene::value_histogram(f, cst, 4) == std::vector<uint64_t>{2, 0, 0, 0});
}

TEST_CASE("phantoms are deterministic and in range", "[volume][phantom]") {
  for (const auto& name : app::phantom_names()) {
    auto a = app::make_phantom(name, 24);
    auto b = app::make_phantom(name, 24);
    REQUIRE(a.ok());
    REQUIRE(b.ok());
    CHECK(a->data == b->data);
    auto st = scene::compute_stats(*a);
    CHECK(st.nonfinite == 0);
    CHECK(st.max > st.min);
  }
  auto cell = app::make_phantom("cell", 160);
  REQUIRE(cell.ok());
  CHECK(cell->type == scene::VoxelType::U16);
  auto st = scene::compute_stats(*cell);
  // The specimen has structure: medium near 0, membranes and nucleolus near the top of the range.
  CHECK(st.min < 0.05 * 65535);
  CHECK(st.max > 0.85 * 65535);
  CHECK_FALSE(app::make_phantom("nope", 16).ok());
  CHECK_FALSE(app::make_phantom("cell", 1).ok());
}
