// Zarr v2 and OME-Zarr (NGFF 0.4) stores (io/zarr.hpp), written here by hand as the format says:
// the metadata JSON, chunks uncompressed or zlib/gzip, C and F order, both dimension separators,
// missing chunks, a 5-D multiscale store, the decode cache's row-at-a-time path; each broken one is
// one clear error. Stores with blosc and zstd chunks come from python3-zarr (tests/python).
#include "test_support.hpp"

#include <interfero/io/volume_io.hpp>
#include <interfero/io/zarr.hpp>
#include <interfero/scene/pyramid.hpp>

#include <zlib.h>

#include <cmath>
#include <cstring>
#include <fstream>

using namespace interfero;
namespace fs = std::filesystem;

namespace {

void write_bytes(const fs::path& p, const std::vector<uint8_t>& b) {
  fs::create_directories(p.parent_path());
  std::ofstream(p, std::ios::binary).write(reinterpret_cast<const char*>(b.data()), std::streamsize(b.size()));
}

std::vector<uint8_t> compress(const std::vector<uint8_t>& raw, bool gzip) {
  z_stream zs{};
  deflateInit2(&zs, 6, Z_DEFLATED, gzip ? 15 + 16 : 15, 8, Z_DEFAULT_STRATEGY);
  std::vector<uint8_t> out(compressBound(uLong(raw.size())) + 64);
  zs.next_in = const_cast<Bytef*>(raw.data());
  zs.avail_in = uInt(raw.size());
  zs.next_out = out.data();
  zs.avail_out = uInt(out.size());
  deflate(&zs, Z_FINISH);
  out.resize(zs.total_out);
  deflateEnd(&zs);
  return out;
}

// The value of array element (idx...) of the test arrays: distinct everywhere.
double value_at(const std::vector<int64_t>& idx) {
  double v = 0;
  for (auto i : idx) v = v * 10 + double(i);
  return v;
}

// A chunked uint16 (or float32) array of `shape` in `dir`, every chunk written except `skip`.
void write_array(const fs::path& dir, const std::vector<int64_t>& shape, const std::vector<int64_t>& chunks, bool fortran,
                 const std::string& sep, const std::string& compressor, bool f32, const std::string& skip = "",
                 const std::string& fill = "0") {
  const size_t nd = shape.size();
  std::string js = "{\"zarr_format\": 2, \"shape\": [";
  for (size_t a = 0; a < nd; ++a) js += (a ? ", " : "") + std::to_string(shape[a]);
  js += "], \"chunks\": [";
  for (size_t a = 0; a < nd; ++a) js += (a ? ", " : "") + std::to_string(chunks[a]);
  js += std::string("], \"dtype\": \"") + (f32 ? "<f4" : "<u2") + "\", \"order\": \"" + (fortran ? "F" : "C") +
        "\", \"fill_value\": " + fill + ", \"filters\": null, \"dimension_separator\": \"" + sep + "\", \"compressor\": " +
        (compressor == "none" ? std::string("null") : "{\"id\": \"" + compressor + "\", \"level\": 1}") + "}";
  fs::create_directories(dir);
  std::ofstream(dir / ".zarray") << js;
  std::vector<int64_t> grid(nd), at(nd, 0);
  for (size_t a = 0; a < nd; ++a) grid[a] = (shape[a] + chunks[a] - 1) / chunks[a];
  int64_t per = 1;
  for (auto c : chunks) per *= c;
  for (;;) {
    std::string key;
    for (size_t a = 0; a < nd; ++a) key += (a ? sep : "") + std::to_string(at[a]);
    std::vector<uint8_t> raw;
    std::vector<int64_t> e(nd), g(nd);
    for (int64_t k = 0; k < per; ++k) {
      int64_t rest = k;
      for (size_t s = 0; s < nd; ++s) {
        const size_t a = fortran ? s : nd - 1 - s;
        e[a] = rest % chunks[a];
        rest /= chunks[a];
      }
      for (size_t a = 0; a < nd; ++a) g[a] = at[a] * chunks[a] + e[a];
      const double v = value_at(g);  // (outside the array: the chunk's padding, any value)
      if (f32) {
        const float x = float(v) + 0.25f;
        const auto* p = reinterpret_cast<const uint8_t*>(&x);
        raw.insert(raw.end(), p, p + 4);
      } else {
        const uint16_t x = uint16_t(v);
        raw.push_back(uint8_t(x & 0xff));
        raw.push_back(uint8_t(x >> 8));
      }
    }
    if (key != skip) write_bytes(dir / key, compressor == "none" ? raw : compress(raw, compressor == "gzip"));
    size_t a = nd;
    bool done = true;
    while (a-- > 0) {
      if (++at[a] < grid[a]) {
        done = false;
        break;
      }
      at[a] = 0;
    }
    if (done) break;
  }
}

}  // namespace

TEST_CASE("Zarr v2: C and F order, both separators, zlib, gzip and none, a missing chunk is the fill value", "[zarr]") {
  const fs::path dir = test::scratch_dir("zarr");
  struct Case {
    const char* name;
    bool fortran;
    const char* sep;
    const char* compressor;
  };
  for (const Case& c : {Case{"c_dot_zlib", false, ".", "zlib"}, Case{"f_slash_gzip", true, "/", "gzip"},
                        Case{"c_slash_none", false, "/", "none"}}) {
    INFO(c.name);
    const fs::path store = dir / c.name;
    // [z, y, x] = 5 x 6 x 7 in chunks of 2 x 4 x 3: partial chunks at every far edge; chunk 1,1,1 missing.
    write_array(store, {5, 6, 7}, {2, 4, 3}, c.fortran, c.sep, c.compressor, false,
                std::string("1") + c.sep + "1" + c.sep + "1", "7");
    io::VolumeFileInfo fi;
    auto v = io::open_volume(store, &fi);
    REQUIRE(v.ok());
    CHECK(fi.format == "Zarr");
    REQUIRE(v->dims == std::array<int64_t, 3>{7, 6, 5});
    CHECK(v->type == scene::VoxelType::U16);
    for (int64_t z = 0; z < 5; ++z)
      for (int64_t y = 0; y < 6; ++y)
        for (int64_t x = 0; x < 7; ++x) {
          const bool missing = z / 2 == 1 && y / 4 == 1 && x / 3 == 1;
          const double want = missing ? 7 : value_at({z, y, x});
          REQUIRE(v->value(uint64_t((z * 6 + y) * 7 + x)) == want);
        }
    CHECK_THAT(fi.notes.back(), Catch::Contains("1 missing"));
  }
}

TEST_CASE("OME-Zarr: multiscales levels, t and c chosen, scale as spacing, units", "[zarr]") {
  const fs::path store = test::scratch_dir("omezarr") / "image.zarr";
  fs::create_directories(store);
  std::ofstream(store / ".zgroup") << R"({"zarr_format": 2})";
  std::ofstream(store / ".zattrs") << R"({"multiscales": [{"version": "0.4", "axes": [
      {"name": "t", "type": "time"}, {"name": "c", "type": "channel"},
      {"name": "z", "type": "space", "unit": "micrometer"}, {"name": "y", "type": "space", "unit": "micrometer"},
      {"name": "x", "type": "space", "unit": "micrometer"}],
    "datasets": [
      {"path": "0", "coordinateTransformations": [{"type": "scale", "scale": [1, 1, 2.0, 0.5, 0.5]}]},
      {"path": "1", "coordinateTransformations": [{"type": "scale", "scale": [1, 1, 4.0, 1.0, 1.0]}]}]}]})";
  write_array(store / "0", {2, 3, 4, 6, 8}, {1, 2, 4, 3, 5}, false, "/", "zlib", true);
  write_array(store / "1", {2, 3, 2, 3, 4}, {1, 1, 2, 3, 4}, false, "/", "gzip", true);
  // What the viewer's automatic preview chooses by: each level's bytes of one t and c, from the
  // metadata alone (4 x 6 x 8 and 2 x 3 x 4 float32), and the level that rule picks from them.
  const auto level_bytes = io::zarr_level_bytes(store);
  CHECK(level_bytes == std::vector<uint64_t>{768, 96});
  CHECK(scene::preview_level(level_bytes, 100) == 1);
  CHECK(scene::preview_level(level_bytes, 200) == 0);  // (level 0 is not above four times the budget)
  auto read = [&](int level, int t, int c) {
    io::VolumeReadOptions o;
    o.level = level;
    o.time = t;
    o.channel = c;
    io::VolumeFileInfo fi;
    auto v = io::open_volume(store, &fi, nullptr, o);
    if (v) CHECK(fi.format == "OME-Zarr");
    return v;
  };
  auto v = read(0, 1, 2);
  REQUIRE(v.ok());
  REQUIRE(v->dims == std::array<int64_t, 3>{8, 6, 4});
  CHECK(v->type == scene::VoxelType::F32);
  CHECK(v->spacing == std::array<double, 3>{0.5, 0.5, 2.0});
  CHECK(v->unit == "um");
  for (int64_t z = 0; z < 4; ++z)
    for (int64_t y = 0; y < 6; ++y)
      for (int64_t x = 0; x < 8; ++x) REQUIRE(v->value(uint64_t((z * 6 + y) * 8 + x)) == float(value_at({1, 2, z, y, x})) + 0.25f);
  auto coarse = read(1, 0, 0);
  REQUIRE(coarse.ok());
  CHECK(coarse->dims == std::array<int64_t, 3>{4, 3, 2});
  CHECK(coarse->spacing == std::array<double, 3>{1.0, 1.0, 4.0});
  // Bad choices and broken metadata: one error each, naming the store.
  auto bad_level = read(2, 0, 0);
  REQUIRE_FALSE(bad_level.ok());
  CHECK_THAT(bad_level.error().message, Catch::Contains("levels 0 to 1"));
  auto bad_time = read(0, 5, 0);
  REQUIRE_FALSE(bad_time.ok());
  CHECK_THAT(bad_time.error().message, Catch::Contains("2 time points"));
  auto bad_channel = read(0, 0, 3);
  REQUIRE_FALSE(bad_channel.ok());
  CHECK_THAT(bad_channel.error().message, Catch::Contains("3 channels"));
}

TEST_CASE("Zarr: broken stores are one clear error", "[zarr]") {
  const fs::path dir = test::scratch_dir("zarr_bad");
  auto err = [&](const std::string& name, const std::string& zarray, const std::string& expect) {
    const fs::path store = dir / name;
    fs::create_directories(store);
    std::ofstream(store / ".zarray") << zarray;
    auto v = io::open_volume(store);
    INFO(name);
    REQUIRE_FALSE(v.ok());
    CHECK_THAT(v.error().message, Catch::Contains(store.string()) && Catch::Contains(expect));
  };
  const std::string ok_head = R"({"zarr_format": 2, "shape": [2, 2, 2], "chunks": [2, 2, 2], "order": "C", )";
  err("notjson", "{shape", "not JSON");
  err("v3", R"({"zarr_format": 3})", "zarr_format must be 2");
  err("dtype", ok_head + R"("dtype": "<c8", "compressor": null, "fill_value": 0})", "dtype '<c8'");
  err("lz4", ok_head + R"("dtype": "<u2", "compressor": {"id": "lz4"}, "fill_value": 0})", "the compressor 'lz4' is not one");
  err("shape", R"({"zarr_format": 2, "shape": [0, 2, 2], "chunks": [1, 1, 1], "dtype": "<u2"})", "not a size");
  // Chunks of 2^64 values (four sizes of 65536): a product that wraps to 0 in 64 bits is still too large.
  err("wrap", R"({"zarr_format": 2, "shape": [1, 1, 1, 1, 1], "chunks": [65536, 65536, 65536, 65536, 1], "dtype": "|u1",
      "compressor": null, "fill_value": 0})", "are more than 1 GiB");
  err("nullfill", ok_head + R"("dtype": "<u2", "compressor": null, "fill_value": null})", "missing and the fill value is null");
  // A chunk of the wrong size, and a corrupt zlib chunk.
  {
    const fs::path store = dir / "short";
    fs::create_directories(store);
    std::ofstream(store / ".zarray") << ok_head + R"("dtype": "<u2", "compressor": null, "fill_value": 0})";
    std::ofstream(store / "0.0.0") << "abc";
    auto v = io::open_volume(store);
    REQUIRE_FALSE(v.ok());
    CHECK_THAT(v.error().message, Catch::Contains("chunk 0.0.0 holds 3 bytes where 16"));
  }
  {
    const fs::path store = dir / "corrupt";
    fs::create_directories(store);
    std::ofstream(store / ".zarray") << ok_head + R"("dtype": "<u2", "compressor": {"id": "zlib"}, "fill_value": 0})";
    std::ofstream(store / "0.0.0") << "not zlib data at all";
    auto v = io::open_volume(store);
    REQUIRE_FALSE(v.ok());
    CHECK_THAT(v.error().message, Catch::Contains("chunk 0.0.0"));
    // A chunk file far larger than any compressor makes of 16 bytes: refused before it is read.
    std::ofstream(store / "0.0.0") << std::string(70000, 'x');
    auto large = io::open_volume(store);
    REQUIRE_FALSE(large.ok());
    CHECK_THAT(large.error().message, Catch::Contains("chunk 0.0.0 holds 70000 bytes, more than any compressor makes of 16"));
    std::ofstream(store / "0.0.0") << "not zlib data at all";
    // The same bytes as a blosc and as a zstd chunk: neither decoder is handed a frame it would trust.
    for (const char* id : {"blosc", "zstd"}) {
      std::ofstream(store / ".zarray") << ok_head + R"("dtype": "<u2", "compressor": {"id": ")" + id + R"("}, "fill_value": 0})";
      auto w = io::open_volume(store);
      INFO(id);
      REQUIRE_FALSE(w.ok());
      CHECK_THAT(w.error().message, Catch::Contains("chunk 0.0.0"));
    }
  }
  // A group without multiscales, and a dataset path that leaves the store.
  {
    const fs::path store = dir / "group";
    fs::create_directories(store);
    std::ofstream(store / ".zattrs") << R"({"other": 1})";
    auto v = io::open_volume(store);
    REQUIRE_FALSE(v.ok());
    CHECK_THAT(v.error().message, Catch::Contains("without 'multiscales'"));
    // (members of the wrong type: an axis's and a transformation's "type" given as lists)
    std::ofstream(store / ".zattrs") << R"({"multiscales": [{"axes": [{"name": "x", "type": [1]}], "datasets": [{"path": "a",
        "coordinateTransformations": [{"type": [1, 1, 1]}]}]}]})";
    auto typed = io::open_volume(store);
    REQUIRE_FALSE(typed.ok());
    CHECK_THAT(typed.error().message, Catch::Contains("no .zarray"));
    std::ofstream(store / ".zattrs") << R"({"multiscales": [{"datasets": [{"path": "../x"}]}]})";
    auto w = io::open_volume(store);
    REQUIRE_FALSE(w.ok());
    CHECK_THAT(w.error().message, Catch::Contains("leaves the store"));
  }
}

TEST_CASE("Zarr: a selection above the budget is decoded a row of chunks at a time into the cache, which a rewritten chunk renews",
          "[zarr]") {
  const fs::path dir = test::scratch_dir("zarr_cache");
  const fs::path store = dir / "big.zarr";
  // [z, y, x] = 11 x 6 x 7 in chunks of 4 x 4 x 3 (rows of 4, 4 and 3 slices); chunk 1.0.2 missing.
  write_array(store, {11, 6, 7}, {4, 4, 3}, false, ".", "zlib", false, "1.0.2", "9");
  io::VolumeReadOptions memory;
  memory.map_above = 0;
  auto in_memory = io::open_volume(store, nullptr, nullptr, memory);
  REQUIRE(in_memory.ok());
  CHECK(!in_memory->mapped);
  io::VolumeReadOptions budget;
  budget.map_above = 256;  // bytes: the volume's 924 are more
  budget.cache_dir = dir / "cache";
  io::VolumeFileInfo first;
  auto cached = io::open_volume(store, &first, nullptr, budget);
  REQUIRE(cached.ok());
  CHECK(cached->mapped);
  CHECK(cached->data.empty());
  REQUIRE(cached->voxels().size() == in_memory->voxels().size());
  CHECK(std::memcmp(cached->voxels().data(), in_memory->voxels().data(), in_memory->voxels().size()) == 0);
  CHECK(cached->value(uint64_t((5 * 6 + 1) * 7 + 6)) == 9);  // (z 5, y 1, x 6: the missing chunk)
  CHECK_THAT(first.notes.front(), Catch::Contains("chunks read a row at a time, 1 missing"));
  // (named after the store, not hidden as its `.zarray` would be)
  CHECK_THAT(first.notes.back(), Catch::Contains((dir / "cache" / "big.zarr-").string()) && Catch::Contains(".L0.t0c0."));
  io::VolumeFileInfo second;
  REQUIRE(io::open_volume(store, &second, nullptr, budget).ok());
  CHECK_THAT(second.notes.back(), Catch::Contains("mapped from its decode cache"));
  // A chunk rewritten (the missing one written now): decoded again, and its values are there.
  std::vector<uint8_t> raw(4 * 4 * 3 * 2, 0);
  for (size_t i = 0; i < raw.size(); i += 2) raw[i] = 42;
  write_bytes(store / "1.0.2", compress(raw, false));
  io::VolumeFileInfo third;
  auto renewed = io::open_volume(store, &third, nullptr, budget);
  REQUIRE(renewed.ok());
  CHECK_THAT(third.notes.back(), Catch::Contains("decoded once into"));
  CHECK(renewed->value(uint64_t((5 * 6 + 1) * 7 + 6)) == 42);
  // A broken chunk met on the way stops the decode with its error and leaves no cache behind.
  write_bytes(store / "2.1.0", {1, 2, 3});
  auto broken = io::open_volume(store, nullptr, nullptr, budget);
  REQUIRE(!broken.ok());
  CHECK_THAT(broken.error().message, Catch::Contains("chunk 2.1.0"));
  size_t parts = 0;
  for (const auto& e : fs::directory_iterator(dir / "cache")) parts += e.path().string().find(".part") != std::string::npos;
  CHECK(parts == 0);
}

TEST_CASE("Zarr: a fill value must fit the dtype", "[zarr]") {
  const fs::path dir = test::scratch_dir("zarr_fill");
  auto with_fill = [&](const std::string& name, const std::string& dtype, const std::string& fill) {
    const fs::path store = dir / name;
    fs::create_directories(store);
    std::ofstream(store / ".zarray") << R"({"zarr_format": 2, "shape": [2, 2, 2], "chunks": [2, 2, 2], "dtype": ")" << dtype
                                     << R"(", "compressor": null, "fill_value": )" << fill << "}";
    return io::open_volume(store);
  };
  auto neg = with_fill("neg_u1", "|u1", "-1");
  REQUIRE(!neg.ok());
  CHECK_THAT(neg.error().message, Catch::Contains("fill_value -1 does not fit the array's integer dtype"));
  CHECK(!with_fill("big_i2", "<i2", "40000").ok());
  CHECK(!with_fill("half_u2", "<u2", "1.5").ok());
  CHECK(!with_fill("nan_u2", "<u2", "\"NaN\"").ok());
  auto nan = with_fill("nan_f4", "<f4", "\"NaN\"");
  REQUIRE(nan.ok());
  CHECK(std::isnan(nan->value(3)));
  auto top = with_fill("top_u8", "<u8", "18446744073709551615");
  REQUIRE(top.ok());
  CHECK(top->value(0) == float(18446744073709551615.0));
  auto low = with_fill("low_i2", "<i2", "-32768");
  REQUIRE(low.ok());
  CHECK(low->value(7) == -32768);
}
