// The volume's pyramid (scene/pyramid.hpp, io/pyramid_cache.hpp): each level the mean of the 2x2x2
// voxels it covers over the same box; a mapped file's levels built once into the decode cache and
// mapped from there after; `render --level` and `bench --levels` on top.
#include "test_support.hpp"

#include <interfero/io/nrrd.hpp>
#include <interfero/io/pyramid_cache.hpp>
#include <interfero/io/volume_io.hpp>
#include <interfero/scene/pyramid.hpp>

#include <cmath>
#include <cstring>

using namespace interfero;
namespace fs = std::filesystem;

TEST_CASE("pyramid: a level is the mean of the voxels it covers, over the same box", "[pyramid]") {
  CHECK(scene::level_dims({5, 4, 1}, 1) == std::array<int64_t, 3>{3, 2, 1});
  CHECK(scene::level_dims({5, 4, 1}, 3) == std::array<int64_t, 3>{1, 1, 1});
  CHECK(scene::level_count({64, 32, 8}, 32) == 2);
  CHECK(scene::level_count({1, 1, 1}) == 1);
  // uint16 x + 10 y + 100 z on 5 x 4 x 3: odd edges' last voxels cover one voxel along x and z.
  auto v = scene::make_volume({5, 4, 3}, scene::VoxelType::U16);
  v.spacing = {0.5, 1.0, 2.0};
  for (int64_t z = 0; z < 3; ++z)
    for (int64_t y = 0; y < 4; ++y)
      for (int64_t x = 0; x < 5; ++x) {
        const uint16_t val = uint16_t(x + 10 * y + 100 * z);
        std::memcpy(v.data.data() + 2 * uint64_t(x + 5 * y + 20 * z), &val, 2);
      }
  const auto c = scene::downsample(v);
  REQUIRE(c.dims == std::array<int64_t, 3>{3, 2, 2});
  CHECK(c.type == scene::VoxelType::U16);
  CHECK(c.extent() == v.extent());  // the same box: 2.5 x 4 x 6
  auto at = [&](int64_t x, int64_t y, int64_t z) { return c.value(uint64_t(x + 3 * (y + 2 * z))); };
  CHECK(at(0, 0, 0) == 56);   // x 0-1, y 0-1, z 0-1: 0.5 + 5 + 50 = 55.5, rounded to nearest
  CHECK(at(2, 1, 0) == 79);   // x = 4 only, y 2-3, z 0-1: 4 + 25 + 50
  CHECK(at(2, 1, 1) == 229);  // x = 4, y 2-3, z = 2 only: 4 + 25 + 200
  // float32 keeps fractions.
  auto f = scene::make_volume({2, 1, 1}, scene::VoxelType::F32);
  const float fv[2] = {1.0f, 2.0f};
  std::memcpy(f.data.data(), fv, 8);
  CHECK(scene::downsample(f).value(0) == 1.5);
}

TEST_CASE("pyramid: a mapped file's levels are built once into the decode cache, the same as in memory", "[pyramid]") {
  const fs::path dir = test::scratch_dir("pyramid_cache");
  auto v = scene::make_volume({37, 20, 9}, scene::VoxelType::F32);
  for (uint64_t i = 0; i < v.voxel_count(); ++i) {
    const float x = float(std::sin(0.37 * double(i)) * 100.0);
    std::memcpy(v.data.data() + 4 * i, &x, 4);
  }
  REQUIRE(io::write_nrrd(dir / "v.nrrd", v, false).ok());
  io::VolumeReadOptions map_all;
  map_all.map_above = 1;
  auto mapped = io::open_volume(dir / "v.nrrd", nullptr, nullptr, map_all);
  REQUIRE(mapped.ok());
  REQUIRE(mapped->mapped);
  const auto in_memory = scene::downsample(scene::downsample(v));
  for (int pass = 0; pass < 2; ++pass) {
    INFO("pass " << pass);
    std::vector<std::string> notes;
    auto level = io::volume_level(dir / "v.nrrd", *mapped, 2, dir / "cache", &notes);
    REQUIRE(level.ok());
    CHECK(level->mapped);  // from the cache
    REQUIRE(notes.size() == 2);  // levels 1 and 2
    CHECK_THAT(notes[1], Catch::Contains(pass == 0 ? "decoded once into" : "mapped from its decode cache") &&
                             Catch::Contains(".L2.voxels"));
    REQUIRE(level->dims == in_memory.dims);
    CHECK(level->spacing == in_memory.spacing);
    for (uint64_t i = 0; i < in_memory.voxel_count(); ++i) REQUIRE(level->value(i) == in_memory.value(i));
  }
  // In memory: made there, nothing cached.
  std::vector<std::string> notes;
  auto level = io::volume_level("", v, 1, dir / "cache2", &notes);
  REQUIRE(level.ok());
  CHECK_FALSE(level->mapped);
  CHECK(notes.empty());
  CHECK_FALSE(fs::exists(dir / "cache2"));
  // A level the volume does not have: one error naming the range.
  auto beyond = io::volume_level(dir / "v.nrrd", *mapped, 9, dir / "cache", nullptr);
  REQUIRE_FALSE(beyond.ok());
  CHECK_THAT(beyond.error().message, Catch::Contains("levels 0 to 6"));
}
