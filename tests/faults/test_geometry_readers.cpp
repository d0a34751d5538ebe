// Issue 31, items 12 and 14, the parts that need no device: a frame's size against made-up device
// limits (render/frame_limits.hpp), an MRC header's cell that gives some axes no length, and
// spacings outside what a render's float arithmetic keeps finite, from each reader that takes one.
#include "test_support.hpp"

#include <interfero/io/volume_io.hpp>
#include <interfero/render/frame_limits.hpp>
#include <interfero/scene/volume.hpp>

#include <nifti1.h>
#include <spdlog/sinks/ringbuffer_sink.h>
#include <spdlog/spdlog.h>

#include <bit>
#include <cstring>
#include <fstream>

using namespace interfero;
namespace fs = std::filesystem;

namespace {

// Every warning logged while one lives (spdlog's default logger gets a second sink).
class WarningLog {
 public:
  WarningLog() : sink_(std::make_shared<spdlog::sinks::ringbuffer_sink_mt>(64)) {
    sink_->set_pattern("%l: %v");
    spdlog::default_logger()->sinks().push_back(sink_);
  }
  ~WarningLog() {
    auto& sinks = spdlog::default_logger()->sinks();
    sinks.erase(std::remove(sinks.begin(), sinks.end(), sink_), sinks.end());
  }
  std::vector<std::string> warnings() const {
    std::vector<std::string> w;
    for (auto& line : sink_->last_formatted())
      if (line.rfind("warning: ", 0) == 0) w.push_back(line);
    return w;
  }

 private:
  std::shared_ptr<spdlog::sinks::ringbuffer_sink_mt> sink_;
};

// A 4x4x4 float32 MRC2014 file with CELLA = `cell` angstrom over MX MY MZ = 4 4 4.
void write_mrc(const fs::path& p, std::array<float, 3> cell) {
  std::vector<std::byte> b(1024 + 64 * 4);
  auto word = [&](int w, uint32_t v) { std::memcpy(b.data() + 4 * (w - 1), &v, 4); };
  for (int w : {1, 2, 3, 8, 9, 10}) word(w, 4);
  word(4, 2);  // float32
  for (int a = 0; a < 3; ++a) word(11 + a, std::bit_cast<uint32_t>(cell[size_t(a)]));
  word(17, 1), word(18, 2), word(19, 3);
  std::memcpy(b.data() + 208, "MAP ", 4);
  const uint8_t machst[4] = {0x44, 0x44, 0, 0};
  std::memcpy(b.data() + 212, machst, 4);
  for (int i = 0; i < 64; ++i) {
    const float f = float(i);
    std::memcpy(b.data() + 1024 + 4 * i, &f, 4);
  }
  std::ofstream(p, std::ios::binary).write(reinterpret_cast<const char*>(b.data()), std::streamsize(b.size()));
}

// The 4x4x4 volume `file` holds, and check_spacing's verdict on it.
Status spacing_verdict(const fs::path& file) {
  auto v = io::open_volume(file);
  INFO(file.string() << ": " << (v ? "read" : v.error().message));
  REQUIRE(v.ok());
  return scene::check_spacing(v.value(), file.string());
}

std::string message(const Status& s) { return s ? std::string() : s.error().message; }

}  // namespace

TEST_CASE("a frame larger than the device's limits is refused before anything is allocated", "[faults][device]") {
  // lavapipe's figures (measured: 16384 a side, 2 GiB an allocation, 4 GiB an RGBA float image),
  // with 6 GiB available.
  render::FrameDeviceLimits d{"llvmpipe", 16384, (uint64_t(4) << 30) - 1, uint64_t(2) << 30, uint64_t(6) << 30,
                              "the host's available memory"};
  auto fits = [&](int w, int h, uint64_t padded = 0) {
    return render::check_frame_fits(w, h, padded ? padded : render::frame_image_bytes(w, h), d);
  };
  CHECK(fits(640, 480).ok());
  CHECK(fits(11520, 11520).ok());  // 2025 MiB an image
  const Status big = fits(16384, 16384);
  REQUIRE_FALSE(big.ok());
  CHECK(big.error().kind == ErrorKind::Input);
  CHECK_THAT(big.error().message, Catch::Contains("16384x16384") && Catch::Contains("4096 MiB") &&
                                      Catch::Contains("2048 MiB (maxMemoryAllocationSize)") && Catch::Contains("llvmpipe"));
  // The device's padding counts: 2047.8 MiB of pixels that need 2049 MiB do not fit 2048.
  CHECK(fits(11585, 11585, render::frame_image_bytes(11585, 11585)).ok());
  CHECK_FALSE(fits(11585, 11585, uint64_t(2049) << 20).ok());
  // An image past the largest of its format (a device whose allocations may be larger).
  d.max_allocation = uint64_t(8) << 30;
  CHECK_THAT(message(fits(16384, 16384)), Catch::Contains("4095 MiB (maxResourceSize)"));
  // A side past the device's largest 2-D image.
  d.max_image_dimension_2d = 8192;
  CHECK_THAT(message(fits(9000, 10)), Catch::Contains("9000 pixels a side") && Catch::Contains("8192 (maxImageDimension2D)"));
  // An image the device would not create.
  CHECK_THAT(message(render::check_frame_fits(100, 100, 0, d)), Catch::Contains("cannot make an RGBA float image"));
  // Too little memory left for an image and its read-back (2 x 16 bytes a pixel).
  d.available = uint64_t(100) << 20;
  CHECK(fits(1280, 1280).ok());  // 50 MiB
  CHECK_THAT(message(fits(2048, 2048)), Catch::Contains("needs at least 128 MiB") &&
                                            Catch::Contains("100 MiB is available") &&
                                            Catch::Contains("the host's available memory"));
}

TEST_CASE("an MRC cell that gives some axes no length is warned of; an unset one is a note", "[faults][mrc]") {
  const fs::path dir = test::scratch_dir("faults_mrc_cell");
  {
    // y without a length (0) between x and z with 8 angstrom over 4 voxels: warned, y takes x's 2 angstrom.
    write_mrc(dir / "mixed.mrc", {8, 0, 8});
    WarningLog log;
    io::VolumeFileInfo fi;
    auto v = io::open_volume(dir / "mixed.mrc", &fi);
    REQUIRE(v.ok());
    CHECK(v->unit == "angstrom");
    CHECK(v->spacing == std::array<double, 3>{2, 2, 2});
    const auto w = log.warnings();
    REQUIRE(w.size() == 1);
    CHECK_THAT(w[0], Catch::Contains("mixed.mrc") && Catch::Contains("CELLA 8 0 8") && Catch::Contains("no length along y") &&
                         Catch::Contains("the x axis's 2 angstrom"));
  }
  {
    // A negative edge is no length either; so is the first axis's (once the only one read).
    write_mrc(dir / "negative.mrc", {-4, 12, 12});
    WarningLog log;
    auto v = io::open_volume(dir / "negative.mrc");
    REQUIRE(v.ok());
    CHECK(v->unit == "angstrom");
    CHECK(v->spacing == std::array<double, 3>{3, 3, 3});
    REQUIRE(log.warnings().size() == 1);
    CHECK_THAT(log.warnings()[0], Catch::Contains("no length along x;"));
  }
  {
    // 0 0 0: a cell never set, voxel units, said in the notes only.
    write_mrc(dir / "unset.mrc", {0, 0, 0});
    WarningLog log;
    io::VolumeFileInfo fi;
    auto v = io::open_volume(dir / "unset.mrc", &fi);
    REQUIRE(v.ok());
    CHECK(v->unit == "voxel");
    CHECK(v->spacing == std::array<double, 3>{1, 1, 1});
    CHECK(log.warnings().empty());
    CHECK(std::find(fi.notes.begin(), fi.notes.end(), "CELLA is 0 0 0 (unset): spacing 1 voxel") != fi.notes.end());
  }
  {
    // A whole cell: neither.
    write_mrc(dir / "whole.mrc", {4, 8, 12});
    WarningLog log;
    io::VolumeFileInfo fi;
    auto v = io::open_volume(dir / "whole.mrc", &fi);
    REQUIRE(v.ok());
    CHECK(v->spacing == std::array<double, 3>{1, 2, 3});
    CHECK(log.warnings().empty());
    CHECK(fi.notes.empty());
  }
}

TEST_CASE("spacings outside 1e-9 to 1e9 of their unit are refused, from every reader that takes one", "[faults][spacing]") {
  const fs::path dir = test::scratch_dir("faults_spacing");
  std::vector<std::byte> voxels(64 * 4);
  for (int i = 0; i < 64; ++i) {
    const float f = float(i);
    std::memcpy(voxels.data() + 4 * i, &f, 4);
  }
  auto write = [&](const fs::path& p, const std::string& head, bool with_voxels = true) {
    std::ofstream f(p, std::ios::binary);
    f << head;
    if (with_voxels) f.write(reinterpret_cast<const char*>(voxels.data()), std::streamsize(voxels.size()));
  };
  // raw with a JSON sidecar (the issue's case: 1e38 rendered an empty image with exit 0)
  write(dir / "huge.raw", "");
  write(dir / "huge.raw.json", R"({"dims": [4, 4, 4], "type": "float32", "spacing": [1e38, 1, 1], "unit": "um"})", false);
  CHECK_THAT(message(spacing_verdict(dir / "huge.raw")),
             Catch::Contains("huge.raw: spacing along x is 1e+38 um, outside 1e-09 to 1e+09 um"));
  write(dir / "tiny.raw", "");
  write(dir / "tiny.raw.json", R"({"dims": [4, 4, 4], "type": "float32", "spacing": [1, 1, 1e-12]})", false);
  CHECK_THAT(message(spacing_verdict(dir / "tiny.raw")), Catch::Contains("spacing along z is 1e-12"));
  // the ends of the range are in it
  write(dir / "ends.raw", "");
  write(dir / "ends.raw.json", R"({"dims": [4, 4, 4], "type": "float32", "spacing": [1e-9, 1e9, 1]})", false);
  CHECK(spacing_verdict(dir / "ends.raw").ok());
  // NRRD spacings
  write(dir / "v.nrrd", "NRRD0004\ntype: float\ndimension: 3\nsizes: 4 4 4\nspacings: 1 2e9 1\nendian: little\n"
                        "encoding: raw\n\n");
  CHECK_THAT(message(spacing_verdict(dir / "v.nrrd")), Catch::Contains("v.nrrd: spacing along y is 2000000000"));
  // MetaImage ElementSpacing
  write(dir / "v.mha", "ObjectType = Image\nNDims = 3\nDimSize = 4 4 4\nElementType = MET_FLOAT\n"
                       "ElementSpacing = 1 1 1e20\nElementDataFile = LOCAL\n");
  CHECK_THAT(message(spacing_verdict(dir / "v.mha")), Catch::Contains("v.mha: spacing along z is 1e+20 mm"));
  // MRC cell over MX: 2^35 angstrom over 4 voxels (powers of two: exact in the header's float32)
  write_mrc(dir / "v.mrc", {0x1p35f, 4, 4});
  CHECK_THAT(message(spacing_verdict(dir / "v.mrc")), Catch::Contains("v.mrc: spacing along x is 8589934592 angstrom"));
  // NIfTI pixdim
  {
    nifti_1_header h{};
    h.sizeof_hdr = 348;
    h.dim[0] = 3, h.dim[1] = h.dim[2] = h.dim[3] = 4;
    h.datatype = DT_FLOAT32;
    h.bitpix = 32;
    h.pixdim[0] = 1, h.pixdim[1] = 0x1p-40f, h.pixdim[2] = h.pixdim[3] = 1;
    h.vox_offset = 352;
    h.xyzt_units = NIFTI_UNITS_MM;
    std::memcpy(h.magic, "n+1\0", 4);
    std::string head(352, '\0');
    std::memcpy(head.data(), &h, sizeof h);
    write(dir / "v.nii", head);
  }
  CHECK_THAT(message(spacing_verdict(dir / "v.nii")), Catch::Contains("v.nii: spacing along x is 9.094947017729282e-13 mm"));
  // (TIFF resolution and DICOM PixelSpacing reach scene::Volume::spacing the same way; the check
  // is on the volume, whichever reader made it.)
}
