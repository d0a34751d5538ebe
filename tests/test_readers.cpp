// MRC/CCP4 and raw+sidecar readers, and content-based format detection.
#include "test_support.hpp"

#include <interfero/io/mrc.hpp>
#include <interfero/io/nrrd.hpp>
#include <interfero/io/volume_io.hpp>

#include <zlib.h>

#include <bit>
#include <cstring>
#include <fstream>

using namespace interfero;
namespace fs = std::filesystem;

namespace {

// A minimal MRC2014 file: header words set as given, data appended.
struct MrcBuilder {
  std::vector<std::byte> bytes = std::vector<std::byte>(1024);
  bool big = false;
  void word(int w, uint32_t v) {
    if (big) v = __builtin_bswap32(v);
    std::memcpy(bytes.data() + 4 * (w - 1), &v, 4);
  }
  void wordf(int w, float f) { word(w, std::bit_cast<uint32_t>(f)); }
  void header(int nx, int ny, int nz, int mode, std::array<int, 3> order = {1, 2, 3}, int nsymbt = 0) {
    word(1, uint32_t(nx));
    word(2, uint32_t(ny));
    word(3, uint32_t(nz));
    word(4, uint32_t(mode));
    word(5, uint32_t(-2));
    word(6, 3);
    word(7, 0);
    // MX.. and CELLA describe the X, Y, Z space axes: 2 angstrom per voxel along X, 3 along Y, 4 along Z.
    int n[3] = {nx, ny, nz}, m[3];
    for (int k = 0; k < 3; ++k) m[order[k] - 1] = n[k];
    word(8, uint32_t(m[0]));
    word(9, uint32_t(m[1]));
    word(10, uint32_t(m[2]));
    wordf(11, 2.0f * m[0]);
    wordf(12, 3.0f * m[1]);
    wordf(13, 4.0f * m[2]);
    word(17, uint32_t(order[0]));
    word(18, uint32_t(order[1]));
    word(19, uint32_t(order[2]));
    word(24, uint32_t(nsymbt));
    std::memcpy(bytes.data() + 104, "FEI1", 4);
    std::memcpy(bytes.data() + 208, "MAP ", 4);
    const uint8_t machst[4] = {uint8_t(big ? 0x11 : 0x44), uint8_t(big ? 0x11 : 0x44), 0, 0};
    std::memcpy(bytes.data() + 212, machst, 4);
    bytes.resize(1024 + nsymbt);
  }
  template <class T>
  void push(T v) {
    auto u = std::bit_cast<std::array<std::byte, sizeof(T)>>(v);
    if (big) std::reverse(u.begin(), u.end());
    bytes.insert(bytes.end(), u.begin(), u.end());
  }
};

}  // namespace

TEST_CASE("MRC: modes, endianness, spacing from CELLA/MX, extended header", "[mrc]") {
  for (bool big : {false, true})
    for (int mode : {0, 1, 2, 6, 12}) {
      MrcBuilder b;
      b.big = big;
      b.header(3, 2, 2, mode, {1, 2, 3}, 64);
      for (int i = 0; i < 12; ++i) {
        if (mode == 0) b.push(int8_t(i - 6));
        if (mode == 1) b.push(int16_t(100 * i - 600));
        if (mode == 2) b.push(float(0.5f * i));
        if (mode == 6) b.push(uint16_t(1000 * i));
        if (mode == 12) {  // float16: the integers 0 .. 11
          const uint16_t halves[12] = {0x0000, 0x3C00, 0x4000, 0x4200, 0x4400, 0x4500,
                                       0x4600, 0x4700, 0x4800, 0x4880, 0x4900, 0x4980};
          b.push(halves[i]);
        }
      }
      io::MrcInfo info;
      auto v = io::read_mrc(b.bytes, "t.mrc", &info);
      INFO("mode " << mode << (big ? " big" : " little") << (v.ok() ? "" : ": " + v.error().message));
      REQUIRE(v.ok());
      CHECK(v->dims == std::array<int64_t, 3>{3, 2, 2});
      CHECK(v->spacing == std::array<double, 3>{2, 3, 4});
      CHECK(v->unit == "angstrom");
      CHECK(info.extended_header_bytes == 64);
      CHECK(info.exttyp == "FEI1");
      CHECK(info.big_endian == big);
      CHECK(v->origin[0] == -4.0);  // NXSTART -2 at 2 angstrom
      const double expect = mode == 0 ? 5 - 6 : mode == 1 ? 500 - 600 : mode == 2 ? 2.5 : mode == 12 ? 5 : 5000;
      CHECK(v->value(5) == expect);
      CHECK(v->type == (mode == 6 ? scene::VoxelType::U16 : scene::VoxelType::F32));
    }
}

TEST_CASE("MRC: a permuted file (MAPC/MAPR/MAPS) comes out in x, y, z order", "[mrc]") {
  // Columns along z, rows along x, sections along y: file (c, r, s) is volume (x=r, y=s, z=c).
  MrcBuilder b;
  b.header(4, 3, 2, 2, {3, 1, 2});
  for (int s = 0; s < 2; ++s)
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 4; ++c) b.push(float(100 * r + 10 * s + c));  // value = 100 x + 10 y + z
  auto v = io::read_mrc(b.bytes, "p.mrc");
  REQUIRE(v.ok());
  REQUIRE(v->dims == std::array<int64_t, 3>{3, 2, 4});
  for (int z = 0; z < 4; ++z)
    for (int y = 0; y < 2; ++y)
      for (int x = 0; x < 3; ++x) REQUIRE(v->value(uint64_t((z * 2 + y) * 3 + x)) == 100 * x + 10 * y + z);
}

TEST_CASE("MRC: bad files are one clear error", "[mrc]") {
  MrcBuilder b;
  b.header(4, 4, 4, 2);
  b.push(1.0f);
  auto t = io::read_mrc(b.bytes, "short.mrc");
  REQUIRE_FALSE(t.ok());
  CHECK_THAT(t.error().message, Catch::Contains("truncated"));
  MrcBuilder m;
  m.header(1, 1, 1, 4);
  CHECK_THAT(io::read_mrc(m.bytes, "c.mrc").error().message, Catch::Contains("complex"));
  MrcBuilder o;
  o.header(1, 1, 1, 2, {1, 1, 3});
  o.push(1.0f);
  CHECK_THAT(io::read_mrc(o.bytes, "o.mrc").error().message, Catch::Contains("is not an axis order"));
  MrcBuilder h;
  h.header(2000000, 1, 1, 2);
  CHECK_THAT(io::read_mrc(h.bytes, "h.mrc").error().message, Catch::Contains("not a valid voxel count"));
  MrcBuilder e;
  e.header(1, 1, 1, 2);
  e.word(24, 1u << 30);
  CHECK_THAT(io::read_mrc(e.bytes, "e.mrc").error().message, Catch::Contains("extended header"));
  CHECK_FALSE(io::read_mrc(std::vector<std::byte>(100), "tiny.mrc").ok());
}

TEST_CASE("MRC: a file cut in its header says it is truncated, and a short permuted map gives info's dimensions", "[mrc]") {
  const fs::path dir = test::scratch_dir("mrc_truncated");
  MrcBuilder b;
  b.header(4, 3, 2, 2, {3, 1, 2});
  {
    // 600 bytes of a 1024-byte header (once: "not a volume format Interfero reads").
    std::ofstream(dir / "cut.mrc", std::ios::binary).write(reinterpret_cast<const char*>(b.bytes.data()), 600);
    auto cut = io::open_volume(dir / "cut.mrc");
    REQUIRE_FALSE(cut.ok());
    CHECK_THAT(cut.error().message, Catch::Contains("truncated: 600 bytes, shorter than the 1024-byte MRC header"));
  }
  // Columns along z, rows along x, sections along y: 3 x 2 x 4 voxels (x y z), as `info` and the
  // reader's volume give them (once, the file's 4x3x2).
  b.push(1.0f);
  auto t = io::read_mrc(b.bytes, "short.mrc");
  REQUIRE_FALSE(t.ok());
  CHECK_THAT(t.error().message, Catch::Contains("where 3 x 2 x 4 voxels (x y z; the file's columns, rows, sections: 4 x 3 x 2)"));
}

TEST_CASE("open_volume picks MRC, gzip-compressed MRC and raw+sidecar by content", "[mrc][raw]") {
  auto dir = test::scratch_dir("readers");
  MrcBuilder b;
  b.header(2, 2, 2, 2);
  for (int i = 0; i < 8; ++i) b.push(float(i));
  b.wordf(20, 0.0f);
  b.wordf(21, 7.0f);
  b.wordf(22, 3.5f);
  { std::ofstream(dir / "map.dat", std::ios::binary).write(reinterpret_cast<const char*>(b.bytes.data()), std::streamsize(b.bytes.size())); }
  io::VolumeFileInfo fi;
  auto v = io::open_volume(dir / "map.dat", &fi);  // the suffix says nothing
  REQUIRE(v.ok());
  CHECK(fi.format == "MRC");
  REQUIRE(fi.header_stats);
  CHECK(fi.header_stats->dmax == 7.0);
  // gzip
  {
    gzFile gz = gzopen((dir / "map.mrc.gz").c_str(), "wb");
    gzwrite(gz, b.bytes.data(), unsigned(b.bytes.size()));
    gzclose(gz);
  }
  io::VolumeFileInfo gi;
  auto g = io::open_volume(dir / "map.mrc.gz", &gi);
  REQUIRE(g.ok());
  CHECK(gi.gzip);
  CHECK(g->data == v->data);
  // raw + sidecar, opened by the data file and by the sidecar
  std::vector<uint16_t> raw = {1, 2, 3, 4, 5, 6, 7, 8};
  for (auto& x : raw) x = __builtin_bswap16(x);  // big endian on disk
  { std::ofstream(dir / "vol.raw", std::ios::binary).write(reinterpret_cast<const char*>(raw.data()), 16); }
  { std::ofstream(dir / "vol.raw.json") << R"({"dims": [2, 2, 2], "type": "uint16", "endian": "big", "spacing": [0.5, 0.5, 1], "unit": "nm"})"; }
  auto r = io::open_volume(dir / "vol.raw");
  REQUIRE(r.ok());
  CHECK(r->type == scene::VoxelType::U16);
  CHECK(r->value(7) == 8);
  CHECK(r->unit == "nm");
  { std::ofstream(dir / "side.json") << R"({"raw": "vol.raw", "dims": [2, 2, 2], "type": "int16", "endian": "big"})"; }
  auto s = io::open_volume(dir / "side.json");
  REQUIRE(s.ok());
  CHECK(s->value(7) == 8);
  { std::ofstream(dir / "bad.json") << R"({"raw": "vol.raw", "dims": [4, 4, 4], "type": "uint16"})"; }
  CHECK_THAT(io::open_volume(dir / "bad.json").error().message, Catch::Contains("needs 128"));
  { std::ofstream(dir / "typo.json") << R"({"raw": "vol.raw", "dims": [2, 2, 2], "type": "uint16", "spacng": [1, 1, 1]})"; }
  CHECK_THAT(io::open_volume(dir / "typo.json").error().message, Catch::Contains("$.spacng: unknown key"));
  // Found by the fuzzer: a value of the wrong type is an error, not an exception.
  { std::ofstream(dir / "wrongtype.json") << R"({"raw": "vol.raw", "dims": [2, 2, 2], "type": 5})"; }
  CHECK_THAT(io::open_volume(dir / "wrongtype.json").error().message, Catch::Contains("$.type must be a string"));
  { std::ofstream(dir / "wronghb.json") << R"({"raw": "vol.raw", "dims": [2, 2, 2], "type": "uint8", "header_bytes": "x"})"; }
  CHECK_THAT(io::open_volume(dir / "wronghb.json").error().message, Catch::Contains("$.header_bytes must be"));
  // Found by the fuzzer: a number beyond double's range is thrown by the parser as out_of_range,
  // not parse_error; it is one error line like any other bad text.
  { std::ofstream(dir / "huge.json") << R"({"raw": "vol.raw", "dims": [2, 2, 1e786260000], "type": "uint8"})"; }
  CHECK_THAT(io::open_volume(dir / "huge.json").error().message, Catch::Contains("not valid JSON"));
  // A gzip bomb guard: a stream claiming more than the bound is refused, not allocated.
  auto bomb = io::gunzip_bounded(std::vector<std::byte>(b.bytes.begin(), b.bytes.end()), 10, "x");
  CHECK_FALSE(bomb.ok());
}

TEST_CASE("large MRC and NRRD files are mapped where their voxels lie as kept, else read; the voxels are the same",
          "[mrc][nrrd]") {
  const fs::path dir = test::scratch_dir("readers_mapped");
  io::VolumeReadOptions map_all;
  map_all.map_above = 1;  // every file is "large"
  map_all.cache_dir = dir / "cache";
  // MRC: modes 2 and 6 in the standard order and native byte order are mapped as they lie; the other
  // byte order, mode 1 or a permuted order (a slice gathered at a time here: the budget is 1 byte)
  // are decoded once into the cache and mapped from there. The same values every way.
  enum class Via { AsItLies, Cache };
  struct MrcCase {
    int mode;
    bool big;
    std::array<int, 3> order;
    Via via;
  };
  for (const MrcCase& c : {MrcCase{2, false, {1, 2, 3}, Via::AsItLies}, MrcCase{6, false, {1, 2, 3}, Via::AsItLies},
                           MrcCase{2, true, {1, 2, 3}, Via::Cache}, MrcCase{6, true, {1, 2, 3}, Via::Cache},
                           MrcCase{2, false, {2, 1, 3}, Via::Cache}, MrcCase{2, false, {3, 1, 2}, Via::Cache},
                           MrcCase{1, false, {2, 3, 1}, Via::Cache}, MrcCase{1, false, {1, 2, 3}, Via::Cache}}) {
    MrcBuilder b;
    b.big = c.big;
    b.header(4, 3, 5, c.mode, c.order, 32);
    for (int i = 0; i < 60; ++i) {
      if (c.mode == 1) b.push(int16_t(7 * i - 100));
      if (c.mode == 2) b.push(float(0.25f * float(i) - 3.0f));
      if (c.mode == 6) b.push(uint16_t(1000 + 13 * i));
    }
    const fs::path file = dir / fmt::format("m{}_{}_{}{}{}.mrc", c.mode, c.big, c.order[0], c.order[1], c.order[2]);
    std::ofstream(file, std::ios::binary).write(reinterpret_cast<const char*>(b.bytes.data()), std::streamsize(b.bytes.size()));
    auto read = io::read_mrc(b.bytes, "in-memory");
    REQUIRE(read.ok());
    // Twice: the second open of a cached one maps the cache at once.
    for (int pass = 0; pass < 2; ++pass) {
      io::VolumeFileInfo fi;
      auto mapped = io::open_volume(file, &fi, nullptr, map_all);
      INFO(file.filename().string() << " pass " << pass);
      REQUIRE(mapped.ok());
      CHECK(mapped->mapped);
      CHECK(mapped->data.empty());
      if (c.via == Via::AsItLies) CHECK(mapped->mapped_offset == 1024 + 32);
      if (c.via == Via::Cache) {
        CHECK(mapped->mapped_offset == 0);
        REQUIRE_FALSE(fi.notes.empty());
        CHECK_THAT(fi.notes.back(), Catch::Contains(pass == 0 ? "decoded once into" : "mapped from its decode cache"));
      }
      REQUIRE(mapped->dims == read->dims);
      CHECK(mapped->type == read->type);
      CHECK(mapped->spacing == read->spacing);
      CHECK(mapped->origin == read->origin);
      for (uint64_t i = 0; i < read->voxel_count(); ++i) REQUIRE(mapped->value(i) == read->value(i));
    }
  }
  // An edited file is decoded again (its size and time are in the cache's name), and nothing is
  // left half-written.
  size_t cached = 0;
  for (const auto& e : fs::directory_iterator(dir / "cache")) {
    // (each decoded file beside its checksums)
    CHECK((e.path().extension() == ".voxels" || e.path().extension() == ".sum"));
    if (e.path().extension() == ".voxels") CHECK(fs::exists(e.path().string() + ".sum"));
    cached += e.path().extension() == ".voxels";
  }
  CHECK(cached == 6);
  // NRRD: raw uint16 in the native order (attached and detached) is mapped; gzip or the other byte
  // order is decoded through the cache.
  auto ramp = scene::make_volume({5, 4, 3}, scene::VoxelType::U16);
  for (uint64_t i = 0; i < ramp.voxel_count(); ++i) {
    const uint16_t x = uint16_t(40 * i + 3);
    std::memcpy(ramp.data.data() + 2 * i, &x, 2);
  }
  const fs::path attached = dir / "ramp.nrrd", zipped = dir / "ramp_gz.nrrd";
  REQUIRE(io::write_nrrd(attached, ramp, false).ok());
  REQUIRE(io::write_nrrd(zipped, ramp, true).ok());
  {
    std::ofstream(dir / "ramp.raw", std::ios::binary).write(reinterpret_cast<const char*>(ramp.data.data()), 120);
    std::ofstream(dir / "ramp.nhdr") << "NRRD0004\ntype: ushort\ndimension: 3\nsizes: 5 4 3\nendian: "
                                     << (std::endian::native == std::endian::little ? "little" : "big")
                                     << "\nencoding: raw\ndata file: ramp.raw\n";
    // Voxels at an odd offset: never used in place (a misaligned uint16 is undefined behaviour to
    // load), decoded through the cache instead.
    std::ofstream odd(dir / "ramp_odd.nrrd", std::ios::binary);
    odd << "NRRD0004\ntype: ushort\ndimension: 3\nsizes: 5 4 3\nendian: "
        << (std::endian::native == std::endian::little ? "little" : "big") << "\nencoding: raw\n# \n\n";
    REQUIRE(odd.tellp() % 2 == 1);
    odd.write(reinterpret_cast<const char*>(ramp.data.data()), 120);
    odd.close();
    std::ofstream(dir / "ramp_be.nhdr") << "NRRD0004\ntype: ushort\ndimension: 3\nsizes: 5 4 3\nendian: "
                                        << (std::endian::native == std::endian::little ? "big" : "little")
                                        << "\nencoding: raw\ndata file: ramp.raw\n";
  }
  for (const auto& [name, mapped_expected] : std::vector<std::pair<std::string, bool>>{
           {"ramp.nrrd", true}, {"ramp.nhdr", true}, {"ramp_gz.nrrd", false}, {"ramp_be.nhdr", false},
           {"ramp_odd.nrrd", false}}) {
    INFO(name);
    io::VolumeFileInfo fi;
    auto v = io::open_volume(dir / name, &fi, nullptr, map_all);
    REQUIRE(v.ok());
    REQUIRE(v->dims == ramp.dims);
    const bool swapped = name == "ramp_be.nhdr";
    for (uint64_t i = 0; i < ramp.voxel_count(); ++i) {
      const uint16_t x = uint16_t(40 * i + 3);
      REQUIRE(v->value(i) == double(swapped ? __builtin_bswap16(x) : x));
    }
    CHECK_THAT(fi.notes.empty() ? "" : fi.notes.back(),
               Catch::Contains(mapped_expected ? "is mapped, not read" : "decoded once into"));
    CHECK(v->mapped);
  }
  // A mapped file is never written: the NaN repair copies (scene::sanitize_volume), and a mapped
  // volume written out (write_nrrd) writes its voxels.
  auto again = io::open_volume(attached, nullptr, nullptr, map_all);
  REQUIRE(again.ok());
  REQUIRE(again->mapped);
  REQUIRE(io::write_nrrd(dir / "copy.nrrd", *again, false).ok());
  auto copy = io::open_volume(dir / "copy.nrrd");
  REQUIRE(copy.ok());
  for (uint64_t i = 0; i < ramp.voxel_count(); ++i) REQUIRE(copy->value(i) == ramp.value(i));
}
