// NRRD reading: attached and detached headers, raw and gzip, endianness, spacings, bad files.
#include "test_support.hpp"

#include <interfero/io/nrrd.hpp>
#include <interfero/io/volume_io.hpp>

#include <zlib.h>

#include <cstring>
#include <fstream>

using namespace interfero;
namespace fs = std::filesystem;

namespace {
void write_file(const fs::path& p, const std::string& header, const std::string& data) {
  std::ofstream f(p, std::ios::binary);
  f << header;
  f.write(data.data(), std::streamsize(data.size()));
}
std::string bytes_u16(std::initializer_list<uint16_t> v, bool big) {
  std::string s;
  for (uint16_t x : v) {
    if (big) {
      s.push_back(char(x >> 8));
      s.push_back(char(x & 0xff));
    } else {
      s.push_back(char(x & 0xff));
      s.push_back(char(x >> 8));
    }
  }
  return s;
}
std::string error_of(const fs::path& p) {
  auto r = io::open_volume(p);
  REQUIRE_FALSE(r.ok());
  CHECK(r.error().kind == ErrorKind::Input);
  return r.error().message;
}
}  // namespace

TEST_CASE("NRRD attached raw, little and big endian, with spacings and units", "[nrrd]") {
  auto dir = test::scratch_dir("nrrd_basic");
  const std::string hdr = "NRRD0004\ntype: ushort\ndimension: 3\nsizes: 2 1 2\nspacings: 0.5 1 2\n"
                          "space units: \"mm\" \"mm\" \"mm\"\nendian: ";
  write_file(dir / "le.nrrd", hdr + "little\nencoding: raw\n\n", bytes_u16({1, 2, 300, 65535}, false));
  write_file(dir / "be.nrrd", hdr + "big\nencoding: raw\n\n", bytes_u16({1, 2, 300, 65535}, true));
  for (const char* f : {"le.nrrd", "be.nrrd"}) {
    auto v = io::open_volume(dir / f);
    REQUIRE(v.ok());
    CHECK(v->type == scene::VoxelType::U16);
    CHECK(v->dims == std::array<int64_t, 3>{2, 1, 2});
    CHECK(v->spacing == std::array<double, 3>{0.5, 1, 2});
    CHECK(v->unit == "mm");
    CHECK(v->value(0) == 1);
    CHECK(v->value(2) == 300);
    CHECK(v->value(3) == 65535);
  }
}

TEST_CASE("NRRD gzip and detached headers, space directions, signed types to float", "[nrrd]") {
  auto dir = test::scratch_dir("nrrd_more");
  scene::Volume v = scene::make_volume({3, 2, 2}, scene::VoxelType::F32);
  auto* p = reinterpret_cast<float*>(v.data.data());
  for (int i = 0; i < 12; ++i) p[i] = float(i) * 0.25f - 1.0f;
  v.spacing = {1.5, 1.5, 3};
  REQUIRE(io::write_nrrd(dir / "g.nrrd", v, true).ok());
  auto g = io::open_volume(dir / "g.nrrd");
  REQUIRE(g.ok());
  CHECK(g->data == v.data);
  CHECK(g->spacing == v.spacing);

  // Detached: a .nhdr naming its raw data file.
  std::string raw;
  for (int16_t x : {int16_t(-5), int16_t(7)}) raw.append(reinterpret_cast<const char*>(&x), 2);
  write_file(dir / "d.raw", "", raw);
  write_file(dir / "d.nhdr",
             "NRRD0005\n# comment\ntype: short\ndimension: 3\nsizes: 1 1 2\n"
             "space directions: (0.7,0,0) (0,0.8,0) (0,0,3)\nendian: little\nencoding: raw\ndata file: d.raw\n",
             "");
  auto d = io::open_volume(dir / "d.nhdr");
  REQUIRE(d.ok());
  CHECK(d->type == scene::VoxelType::F32);
  CHECK(d->value(0) == -5);
  CHECK(d->value(1) == 7);
  CHECK(d->spacing[0] == Approx(0.7));
  CHECK(d->spacing[2] == Approx(3.0));
}

TEST_CASE("bad NRRD files give one clear error naming the file", "[nrrd]") {
  auto dir = test::scratch_dir("nrrd_bad");
  const std::string ok_hdr = "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 4 4 4\nencoding: raw\n\n";
  write_file(dir / "trunc.nrrd", ok_hdr, std::string(10, 'x'));
  CHECK_THAT(error_of(dir / "trunc.nrrd"), Catch::Contains("truncated") && Catch::Contains("trunc.nrrd"));
  write_file(dir / "type.nrrd", "NRRD0004\ntype: complex\ndimension: 3\nsizes: 1 1 1\nencoding: raw\n\n", "x");
  CHECK_THAT(error_of(dir / "type.nrrd"), Catch::Contains("type 'complex' is not supported"));
  // (2-D images are one-slice volumes now: tests/test_metaimage.cpp; four dimensions are refused.)
  write_file(dir / "dim.nrrd", "NRRD0004\ntype: uchar\ndimension: 4\nsizes: 1 1 1 1\nencoding: raw\n\n", "x");
  CHECK_THAT(error_of(dir / "dim.nrrd"), Catch::Contains("4-dimensional"));
  write_file(dir / "huge.nrrd", "NRRD0004\ntype: float\ndimension: 3\nsizes: 100000 100000 100000\nendian: little\nencoding: gzip\n\n", "abc");
  CHECK_THAT(error_of(dir / "huge.nrrd"), Catch::Contains("not a valid voxel count") || Catch::Contains("corrupt"));
  write_file(dir / "biggz.nrrd", "NRRD0004\ntype: float\ndimension: 3\nsizes: 1000 1000 1000\nendian: little\nencoding: gzip\n\n", "abc");
  CHECK_THAT(error_of(dir / "biggz.nrrd"), Catch::Contains("corrupt"));
  write_file(dir / "badgz.nrrd", "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 2 2 2\nencoding: gzip\n\n", std::string(40, 'z'));
  CHECK_THAT(error_of(dir / "badgz.nrrd"), Catch::Contains("gzip data"));
  write_file(dir / "noendian.nrrd", "NRRD0004\ntype: short\ndimension: 3\nsizes: 1 1 1\nencoding: raw\n\n", "xx");
  CHECK_THAT(error_of(dir / "noendian.nrrd"), Catch::Contains("endian"));
  write_file(dir / "spacing.nrrd", "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 1 1 1\nspacings: 1 -1 1\nencoding: raw\n\n", "x");
  CHECK_THAT(error_of(dir / "spacing.nrrd"), Catch::Contains("positive length"));
  write_file(dir / "empty.nrrd", "", "");
  CHECK_THAT(error_of(dir / "empty.nrrd"), Catch::Contains("empty"));
  write_file(dir / "other.bin", "hello world", "");
  CHECK_THAT(error_of(dir / "other.bin"), Catch::Contains("not a volume format"));
  CHECK_THAT(error_of(dir), Catch::Contains("is a directory"));
  CHECK_THAT(error_of(dir / "absent.nrrd"), Catch::Contains("no such file"));
}
