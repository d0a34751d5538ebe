// The registry of volume formats (io/reader.hpp): one interface for every format, the sniff by
// content with its strong and weak matches, options refused by name, and a format added as one
// registration.
#include "test_support.hpp"

#include <interfero/io/nrrd.hpp>
#include <interfero/io/reader.hpp>
#include <interfero/io/volume_io.hpp>

#include <zlib.h>

#include <cstring>
#include <fstream>

using namespace interfero;
namespace fs = std::filesystem;

namespace {

void write_bytes(const fs::path& p, std::span<const std::byte> b) {
  std::ofstream(p, std::ios::binary).write(reinterpret_cast<const char*>(b.data()), std::streamsize(b.size()));
}

scene::Volume small_volume() {
  scene::Volume v;
  v.dims = {2, 2, 2};
  v.type = scene::VoxelType::U8;
  v.data.resize(8);
  for (int i = 0; i < 8; ++i) v.data[size_t(i)] = std::byte(i);
  return v;
}

}  // namespace

TEST_CASE("every built-in format is a registered reader with a name, a sniff and a read", "[readers][registry]") {
  const auto& readers = io::ReaderRegistry::builtin().readers();
  std::vector<std::string> names;
  for (const auto& r : readers) {
    CHECK_FALSE(r.name.empty());
    CHECK_FALSE(r.description.empty());
    CHECK(r.sniff);
    CHECK(r.read);
    names.push_back(r.name);
  }
  CHECK(names == std::vector<std::string>{"NRRD", "MetaImage", "MRC", "NIfTI", "DICOM", "TIFF", "raw", "Zarr", "slice folder"});
}

TEST_CASE("a read option a format does not honour is refused by name, before the read", "[readers][registry]") {
  auto dir = test::scratch_dir("registry-options");
  REQUIRE(io::write_nrrd(dir / "v.nrrd", small_volume(), false).ok());
  io::VolumeReadOptions channel;
  channel.channel = 1;
  auto c = io::open_volume(dir / "v.nrrd", nullptr, nullptr, channel);
  REQUIRE_FALSE(c.ok());
  CHECK_THAT(c.error().message, Catch::Contains("NRRD holds no channels to choose from (channel 1 asked)") &&
                                    Catch::Contains("applies to MetaImage, DICOM, Zarr and slice folder"));
  io::VolumeReadOptions level;
  level.level = 2;
  CHECK_THAT(io::open_volume(dir / "v.nrrd", nullptr, nullptr, level).error().message,
             Catch::Contains("no levels to choose from (level 2 asked); that option applies to Zarr"));
  io::VolumeReadOptions time;
  time.time = 3;
  CHECK_THAT(io::open_volume(dir / "v.nrrd", nullptr, nullptr, time).error().message, Catch::Contains("time point 3"));
  // The defaults (no channel, level 0, time 0 or unset) choose nothing and read.
  io::VolumeReadOptions none;
  none.time = 0;
  CHECK(io::open_volume(dir / "v.nrrd", nullptr, nullptr, none).ok());
  // A folder of TIFF slices has no channels either; the folder's reader says so.
  fs::create_directories(dir / "slices");
  const std::byte tiff[8] = {std::byte('I'), std::byte('I'), std::byte(42), std::byte(0)};
  write_bytes(dir / "slices" / "s0.tif", tiff);
  CHECK_THAT(io::open_volume(dir / "slices", nullptr, nullptr, channel).error().message,
             Catch::Contains("TIFF slices hold no channels"));
}

TEST_CASE("a format is added as one registration: sniffed by content, read through its source", "[readers][registry]") {
  auto dir = test::scratch_dir("registry-custom");
  // A toy format: "TOY1" then 8 voxels.
  std::vector<std::byte> file(12);
  std::memcpy(file.data(), "TOY1", 4);
  for (int i = 0; i < 8; ++i) file[size_t(4 + i)] = std::byte(10 + i);
  write_bytes(dir / "a.nrrd", file);  // the suffix says nothing
  io::ReaderRegistry registry;
  for (const auto& r : io::ReaderRegistry::builtin().readers()) registry.add(r);
  io::Reader toy{"Toy", "a toy format", 0,
                 [](const io::Source& s) {
                   return s.head().size() >= 4 && std::memcmp(s.head().data(), "TOY1", 4) == 0 ? io::Match::strong
                                                                                              : io::Match::none;
                 },
                 [](io::Source& s) -> Result<scene::Volume> {
                   IFO_TRY(bytes, s.content());
                   scene::Volume v = small_volume();
                   std::memcpy(v.data.data(), bytes.data() + 4, 8);
                   return v;
                 }};
  registry.add(toy);
  io::VolumeFileInfo fi;
  io::VolumeReadOptions o;
  auto source = io::Source::open(dir / "a.nrrd", nullptr, o, fi);
  REQUIRE(source.ok());
  REQUIRE(registry.find(*source) != nullptr);
  CHECK(registry.find(*source)->name == "Toy");
  auto v = registry.read(*source);
  REQUIRE(v.ok());
  CHECK(fi.format == "Toy");
  CHECK(v->value(7) == 17);
  // The built-in registry does not know it, and says which formats it reads.
  CHECK_THAT(io::open_volume(dir / "a.nrrd").error().message,
             Catch::Contains("not a volume format Interfero reads") && Catch::Contains("MRC/CCP4"));
  // Gzip-compressed, the sniff sees the inflated content.
  {
    gzFile gz = gzopen((dir / "a.gz").c_str(), "wb");
    gzwrite(gz, file.data(), unsigned(file.size()));
    gzclose(gz);
  }
  io::VolumeFileInfo gi;
  auto gsource = io::Source::open(dir / "a.gz", nullptr, o, gi);
  REQUIRE(gsource.ok());
  CHECK(gsource->gzip());
  auto g = registry.read(*gsource);
  REQUIRE(g.ok());
  CHECK(g->value(0) == 10);
}

TEST_CASE("a strong match wins over a weak one whatever the order, equals go by the order", "[readers][registry]") {
  auto dir = test::scratch_dir("registry-order");
  write_bytes(dir / "x", std::vector<std::byte>(16, std::byte('x')));
  auto make = [](std::string name, io::Match m) {
    return io::Reader{name, name, 0, [m](const io::Source&) { return m; },
                      [](io::Source&) -> Result<scene::Volume> { return small_volume(); }};
  };
  io::VolumeFileInfo fi;
  io::VolumeReadOptions o;
  auto source = io::Source::open(dir / "x", nullptr, o, fi);
  REQUIRE(source.ok());
  io::ReaderRegistry a;
  a.add(make("weak", io::Match::weak));
  a.add(make("strong", io::Match::strong));
  a.add(make("strong too", io::Match::strong));
  CHECK(a.find(*source)->name == "strong");
  io::ReaderRegistry b;
  b.add(make("none", io::Match::none));
  b.add(make("weak", io::Match::weak));
  b.add(make("weak too", io::Match::weak));
  CHECK(b.find(*source)->name == "weak");
}

TEST_CASE("the files a read takes beside the one opened are listed as its inputs", "[readers][registry]") {
  auto dir = test::scratch_dir("registry-inputs");
  const std::vector<std::byte> data(8, std::byte(3));
  write_bytes(dir / "vol.raw", data);
  { std::ofstream(dir / "vol.raw.json") << R"({"dims": [2, 2, 2], "type": "uint8"})"; }
  { std::ofstream(dir / "side.json") << R"({"raw": "vol.raw", "dims": [2, 2, 2], "type": "uint8"})"; }
  io::VolumeFileInfo beside;
  REQUIRE(io::open_volume(dir / "vol.raw", &beside).ok());
  CHECK(beside.format == "raw");
  CHECK(beside.data_files == std::vector<fs::path>{dir / "vol.raw.json"});
  io::VolumeFileInfo opened;
  REQUIRE(io::open_volume(dir / "side.json", &opened).ok());
  CHECK(opened.data_files == std::vector<fs::path>{dir / "vol.raw"});
}
