// MetaImage (.mha/.mhd) headers written by hand for each feature, read through open_volume (by
// content, whatever the suffix) and compared voxel by voxel with the data written; 2-D images (NRRD
// and MetaImage) as one-slice volumes.
#include "test_support.hpp"

#include <interfero/io/volume_io.hpp>

#include <zlib.h>

#include <bit>
#include <cstring>
#include <fstream>

using namespace interfero;
namespace fs = std::filesystem;

namespace {

void write_file(const fs::path& p, const std::string& header, const std::vector<uint8_t>& data = {}) {
  std::ofstream f(p, std::ios::binary);
  f << header;
  f.write(reinterpret_cast<const char*>(data.data()), std::streamsize(data.size()));
}

template <class T>
std::vector<uint8_t> bytes_of(const std::vector<T>& v, bool big_endian = false) {
  std::vector<uint8_t> out(v.size() * sizeof(T));
  std::memcpy(out.data(), v.data(), out.size());
  if (big_endian != (std::endian::native == std::endian::big))
    for (size_t i = 0; i < v.size(); ++i) std::reverse(out.begin() + long(i * sizeof(T)), out.begin() + long((i + 1) * sizeof(T)));
  return out;
}

std::vector<uint8_t> zlib_compress(const std::vector<uint8_t>& in) {
  uLongf n = compressBound(uLong(in.size()));
  std::vector<uint8_t> out(n);
  REQUIRE(compress(out.data(), &n, in.data(), uLong(in.size())) == Z_OK);
  out.resize(n);
  return out;
}

void check_values(const scene::Volume& v, const std::vector<double>& want) {
  REQUIRE(v.voxel_count() == want.size());
  for (size_t i = 0; i < want.size(); ++i) {
    INFO("voxel " << i);
    CHECK(v.value(i) == want[i]);
  }
}

std::string error_of(const fs::path& p, io::VolumeReadOptions o = {}) {
  auto v = io::open_volume(p, nullptr, nullptr, o);
  REQUIRE_FALSE(v.ok());
  CHECK(v.error().kind == ErrorKind::Input);
  return v.error().message;
}

}  // namespace

TEST_CASE("MetaImage: every element type, both byte orders, LOCAL data, spacing and the unit", "[metaimage]") {
  const auto dir = test::scratch_dir("mha_types");
  const std::vector<double> values = {0, 1, 2, 3, 4, 5, 6, 100};
  auto header = [](const std::string& type, bool msb) {
    return "ObjectType = Image\nNDims = 3\nBinaryData = True\nBinaryDataByteOrderMSB = " + std::string(msb ? "True" : "False") +
           "\nDimSize = 2 2 2\nElementSpacing = 0.5 0.25 2\nElementType = " + type + "\nElementDataFile = LOCAL\n";
  };
  for (bool msb : {false, true}) {
    INFO("MSB " << msb);
    auto run = [&](const std::string& type, const std::vector<uint8_t>& data) {
      INFO(type);
      const fs::path p = dir / (type + (msb ? "_be" : "_le") + ".dat");  // the suffix says nothing
      write_file(p, header(type, msb), data);
      io::VolumeFileInfo fi;
      auto v = io::open_volume(p, &fi);
      REQUIRE(v.ok());
      CHECK(fi.format == "MetaImage");
      CHECK(v->dims == std::array<int64_t, 3>{2, 2, 2});
      CHECK(v->spacing == std::array<double, 3>{0.5, 0.25, 2});
      CHECK(v->unit == "mm");
      check_values(v.value(), values);
    };
    auto as = [&](auto tag) {
      using T = decltype(tag);
      std::vector<T> t(values.begin(), values.end());
      return bytes_of(t, msb);
    };
    run("MET_UCHAR", as(uint8_t{}));
    run("MET_CHAR", as(int8_t{}));
    run("MET_USHORT", as(uint16_t{}));
    run("MET_SHORT", as(int16_t{}));
    run("MET_UINT", as(uint32_t{}));
    run("MET_INT", as(int32_t{}));
    run("MET_LONG", as(int32_t{}));
    run("MET_ULONG", as(uint32_t{}));
    run("MET_LONG_LONG", as(int64_t{}));
    run("MET_ULONG_LONG", as(uint64_t{}));
    run("MET_FLOAT", as(float{}));
    run("MET_DOUBLE", as(double{}));
  }
}

TEST_CASE("MetaImage: data beside the header, compressed, after a HeaderSize, as the last bytes, in lists and patterns",
          "[metaimage]") {
  const auto dir = test::scratch_dir("mha_files");
  const std::vector<uint16_t> data = {10, 20, 30, 40, 50, 60, 70, 80};
  const std::vector<double> want(data.begin(), data.end());
  const auto raw = bytes_of(data);
  const std::string head = "NDims = 3\nDimSize = 2 2 2\nElementSize = 1 1 3\nElementType = MET_USHORT\n";
  // .mhd + .raw
  write_file(dir / "v.raw", "", raw);
  write_file(dir / "v.mhd", head + "ElementDataFile = v.raw\n");
  {
    io::VolumeFileInfo fi;
    auto v = io::open_volume(dir / "v.mhd", &fi);
    REQUIRE(v.ok());
    check_values(v.value(), want);
    CHECK(v->spacing[2] == 3.0);  // ElementSize when there is no ElementSpacing
    REQUIRE(fi.data_files.size() == 1);
    CHECK(fi.data_files[0].filename() == "v.raw");
  }
  // .zraw, with and without CompressedDataSize
  const auto z = zlib_compress(raw);
  write_file(dir / "v.zraw", "", z);
  write_file(dir / "z1.mhd", head + "CompressedData = True\nCompressedDataSize = " + std::to_string(z.size()) +
                                 "\nElementDataFile = v.zraw\n");
  write_file(dir / "z2.mhd", head + "CompressedData = True\nElementDataFile = v.zraw\n");
  write_file(dir / "z3.mha", head + "CompressedData = True\nElementDataFile = LOCAL\n", z);
  for (const char* f : {"z1.mhd", "z2.mhd", "z3.mha"}) {
    INFO(f);
    auto v = io::open_volume(dir / f);
    REQUIRE(v.ok());
    check_values(v.value(), want);
  }
  // HeaderSize N (a raw file with 7 bytes before the data) and -1 (the data is the file's last bytes).
  std::vector<uint8_t> skipped = {1, 2, 3, 4, 5, 6, 7};
  skipped.insert(skipped.end(), raw.begin(), raw.end());
  write_file(dir / "h.raw", "", skipped);
  write_file(dir / "h7.mhd", head + "HeaderSize = 7\nElementDataFile = h.raw\n");
  write_file(dir / "hm1.mhd", head + "HeaderSize = -1\nElementDataFile = h.raw\n");
  write_file(dir / "hm1.mha", head + "HeaderSize = -1\nElementDataFile = LOCAL\n", skipped);
  for (const char* f : {"h7.mhd", "hm1.mhd", "hm1.mha"}) {
    INFO(f);
    auto v = io::open_volume(dir / f);
    REQUIRE(v.ok());
    check_values(v.value(), want);
  }
  // A LIST of slice files, and a printf pattern with a step.
  write_file(dir / "s0.raw", "", std::vector<uint8_t>(raw.begin(), raw.begin() + 8));
  write_file(dir / "s1.raw", "", std::vector<uint8_t>(raw.begin() + 8, raw.end()));
  write_file(dir / "list.mhd", head + "ElementDataFile = LIST\ns0.raw\ns1.raw\n");
  write_file(dir / "slice_010.raw", "", std::vector<uint8_t>(raw.begin(), raw.begin() + 8));
  write_file(dir / "slice_015.raw", "", std::vector<uint8_t>(raw.begin() + 8, raw.end()));
  write_file(dir / "pattern.mhd", head + "ElementDataFile = slice_%03d.raw 10 15 5\n");
  for (const char* f : {"list.mhd", "pattern.mhd"}) {
    INFO(f);
    io::VolumeFileInfo fi;
    auto v = io::open_volume(dir / f, &fi);
    REQUIRE(v.ok());
    check_values(v.value(), want);
    CHECK(fi.data_files.size() == 2);
  }
}

TEST_CASE("MetaImage and NRRD 2-D images are one-slice volumes, with a note", "[metaimage][nrrd]") {
  const auto dir = test::scratch_dir("mha_2d");
  const std::vector<float> data = {1.5f, 2.5f, 3.5f, 4.5f, 5.5f, 6.5f};
  write_file(dir / "a.mha", "NDims = 2\nDimSize = 3 2\nElementSpacing = 0.7 0.9\nElementType = MET_FLOAT\nElementDataFile = LOCAL\n",
             bytes_of(data));
  write_file(dir / "a.nrrd", "NRRD0004\ntype: float\ndimension: 2\nsizes: 3 2\nspacings: 0.7 0.9\nendian: little\nencoding: raw\n\n",
             bytes_of(data));
  write_file(dir / "b.nrrd",
             "NRRD0004\ntype: float\ndimension: 2\nsizes: 3 2\nspace dimension: 2\nspace directions: (0.7,0) (0,0.9)\n"
             "endian: little\nencoding: raw\n\n",
             bytes_of(data));
  for (const char* f : {"a.mha", "a.nrrd", "b.nrrd"}) {
    INFO(f);
    io::VolumeFileInfo fi;
    auto v = io::open_volume(dir / f, &fi);
    REQUIRE(v.ok());
    CHECK(v->dims == std::array<int64_t, 3>{3, 2, 1});
    CHECK(v->spacing[0] == Approx(0.7));
    CHECK(v->spacing[1] == Approx(0.9));
    CHECK(v->spacing[2] == Approx(0.7));
    check_values(v.value(), std::vector<double>(data.begin(), data.end()));
    bool noted = false;
    for (const auto& n : fi.notes) noted = noted || n.find("a 2-D image, read as a one-slice volume") != std::string::npos;
    CHECK(noted);
  }
}

TEST_CASE("MetaImage: channels are refused with their count or one is picked, and the transform is reported", "[metaimage]") {
  const auto dir = test::scratch_dir("mha_channels");
  write_file(dir / "rgb.mha",
             "ObjectType = Image\nNDims = 3\nDimSize = 2 1 1\nOffset = 1 2 3\nTransformMatrix = 0 1 0 1 0 0 0 0 1\n"
             "AnatomicalOrientation = RAI\nElementNumberOfChannels = 3\nElementType = MET_UCHAR_ARRAY\nElementDataFile = LOCAL\n",
             {10, 20, 30, 11, 21, 31});
  CHECK_THAT(error_of(dir / "rgb.mha"), Catch::Contains("3 channels per voxel; pick one with --channel 0..2"));
  CHECK_THAT(error_of(dir / "rgb.mha", {3}), Catch::Contains("--channel 3 asked for, the image has 3 channels"));
  io::VolumeFileInfo fi;
  auto g = io::open_volume(dir / "rgb.mha", &fi, nullptr, {1});
  REQUIRE(g.ok());
  check_values(g.value(), {20, 21});
  REQUIRE(fi.metaimage);
  CHECK(fi.metaimage->channels == 3);
  CHECK(fi.metaimage->offset == std::array<double, 3>{1, 2, 3});
  CHECK(fi.metaimage->matrix[1] == 1.0);
  CHECK(fi.metaimage->orientation == "RAI");
  bool warned = false;
  for (const auto& n : fi.notes) warned = warned || n.find("is not the identity") != std::string::npos;
  CHECK(warned);
}

TEST_CASE("MetaImage: bad headers and data are one clear error, before anything large is allocated", "[metaimage]") {
  const auto dir = test::scratch_dir("mha_bad");
  const std::string ok = "NDims = 3\nDimSize = 2 2 2\nElementType = MET_UCHAR\n";
  auto bad = [&](const std::string& name, const std::string& header, const std::vector<uint8_t>& data,
                 const std::string& expect) {
    INFO(name);
    write_file(dir / name, header, data);
    CHECK_THAT(error_of(dir / name), Catch::Contains(expect));
  };
  const std::vector<uint8_t> eight(8, 1);
  bad("4d.mha", "NDims = 4\nDimSize = 2 2 2 2\nElementType = MET_UCHAR\nElementDataFile = LOCAL\n", eight, "4-D and more");
  bad("nodims.mha", "NDims = 3\nElementType = MET_UCHAR\nElementDataFile = LOCAL\n", eight, "DimSize is missing");
  bad("type.mha", "NDims = 3\nDimSize = 2 2 2\nElementType = MET_COMPLEX\nElementDataFile = LOCAL\n", eight,
      "ElementType = MET_COMPLEX: not one of");
  bad("short.mha", ok + "ElementDataFile = LOCAL\n", {1, 2, 3}, "holds 3 bytes of data");
  // A huge DimSize in a small file: refused by the bytes present, not by an allocation.
  bad("huge.mha", "NDims = 3\nDimSize = 100000 100000 100\nElementType = MET_UCHAR\nElementDataFile = LOCAL\n", eight,
      "holds 8 bytes of data");
  bad("missing.mhd", ok + "ElementDataFile = nowhere.raw\n", {}, "nowhere.raw does not exist");
  write_file(dir / "short.raw", "", eight);
  bad("skip.mhd", ok + "HeaderSize = 100\nElementDataFile = short.raw\n", {}, "HeaderSize is beyond short.raw");
  bad("skip.mha", ok + "HeaderSize = 100000\nElementDataFile = LOCAL\n", eight, "HeaderSize is beyond the file");
  bad("self.mhd", ok + "ElementDataFile = self.mhd\n", {}, "names itself as its data file");
  bad("ascii.mha", ok + "BinaryData = False\nElementDataFile = LOCAL\n", eight, "ASCII data is not read");
  bad("list.mhd", ok + "ElementDataFile = LIST\na.raw\n", {}, "a LIST of 1 files for 2 slices");
  bad("pattern.mhd", ok + "ElementDataFile = s%d.raw 1 5 1\n", {}, "the pattern names 5 files for 2 slices");
  bad("pattern2.mhd", ok + "ElementDataFile = s%s.raw 1 2 1\n", {}, "one %d");
  std::vector<uint8_t> big(64, 7);
  bad("zbig.mha", ok + "CompressedData = True\nElementDataFile = LOCAL\n", zlib_compress(big), "expands beyond");
  bad("zbad.mha", ok + "CompressedData = True\nElementDataFile = LOCAL\n", eight, "corrupt");
  bad("spacing.mha", ok + "ElementSpacing = 1 0 1\nElementDataFile = LOCAL\n", eight, "spacings must be positive");
  bad("image.mha", "ObjectType = Tube\nNDims = 3\nDimSize = 2 2 2\nElementType = MET_UCHAR\nElementDataFile = LOCAL\n", eight,
      "not an image");
}
