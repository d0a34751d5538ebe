// The medium's estimate (app/medium.hpp), which the default index map starts from.
#include "test_support.hpp"

#include <interfero/app/medium.hpp>
#include <interfero/app/phantom.hpp>

#include <random>

using namespace interfero;

TEST_CASE("the medium: its level covers the border's noise and leaves the specimen its range", "[medium]") {
  SECTION("a bright cube in uniform noise of 0..100") {
    auto v = scene::make_volume({40, 40, 40}, scene::VoxelType::F32);
    auto* p = reinterpret_cast<float*>(v.data.data());
    std::mt19937 rng(7);
    std::uniform_real_distribution<float> noise(0.0f, 100.0f);
    for (int z = 0; z < 40; ++z)
      for (int y = 0; y < 40; ++y)
        for (int x = 0; x < 40; ++x) {
          const bool cube = x >= 12 && x < 28 && y >= 12 && y < 28 && z >= 12 && z < 28;
          p[(z * 40 + y) * 40 + x] = cube ? 1000.0f + noise(rng) : noise(rng);
        }
    const auto st = scene::sanitize_volume(v, scene::NonFinitePolicy::Error, "t").take();
    const auto m = app::estimate_medium(v, st);
    INFO(m.describe());
    CHECK(m.usable);
    CHECK(m.median == Approx(50).margin(3));
    CHECK(m.level >= 100.0);  // every voxel of the medium at or below it: its cells are empty for the OPD
    CHECK(m.level < 200.0);   // and the specimen keeps its range
  }
  SECTION("the bundled cell specimen") {
    auto v = app::make_phantom("cell", 96).take();
    const auto st = scene::sanitize_volume(v, scene::NonFinitePolicy::Error, "t").take();
    const auto m = app::estimate_medium(v, st);
    INFO(m.describe());
    CHECK(m.usable);
    CHECK(m.level > 0.02 * st.max);  // above the medium's noise (up to 2.6 % of the range at 160^3)
    CHECK(m.level < 0.15 * st.max);
  }
  SECTION("a cryo-EM-like map: zero-mean Gaussian noise as far below the medium as above it") {
    // Noise of 0.25 everywhere, a ball of density 1.5: the data's minimum (about -1.2) lies as far
    // below the medium as the level above it, so the level is past the middle of [min, max]; it is
    // still in the lower half of [median, max], where a specimen keeps its range.
    auto v = scene::make_volume({40, 40, 40}, scene::VoxelType::F32);
    auto* p = reinterpret_cast<float*>(v.data.data());
    std::mt19937 rng(11);
    std::normal_distribution<float> noise(0.0f, 0.25f);
    for (int z = 0; z < 40; ++z)
      for (int y = 0; y < 40; ++y)
        for (int x = 0; x < 40; ++x) {
          const float r2 = float((x - 20) * (x - 20) + (y - 20) * (y - 20) + (z - 20) * (z - 20));
          p[(z * 40 + y) * 40 + x] = (r2 < 100.0f ? 1.5f : 0.0f) + noise(rng);
        }
    const auto st = scene::sanitize_volume(v, scene::NonFinitePolicy::Error, "t").take();
    const auto m = app::estimate_medium(v, st);
    INFO(m.describe() << "; data " << st.min << " .. " << st.max);
    CHECK(m.level > st.min + 0.5 * (st.max - st.min));  // what the criterion from the minimum refused
    CHECK(m.usable);
    CHECK(m.level > 0.5);  // above P99 of the noise (2.33 sigma = 0.58, less the sampling's spread)
    CHECK(m.level < 1.0);
  }
  SECTION("a specimen that fills the box has no medium at its border") {
    auto v = scene::make_volume({20, 20, 20}, scene::VoxelType::F32);
    auto* p = reinterpret_cast<float*>(v.data.data());
    for (int i = 0; i < 8000; ++i) p[i] = float(500 + (i * 37) % 500);
    const auto st = scene::sanitize_volume(v, scene::NonFinitePolicy::Error, "t").take();
    CHECK_FALSE(app::estimate_medium(v, st).usable);
  }
}
