// NIfTI-1/2, TIFF stacks and DICOM series: what each file says comes out in the volume, and each
// kind of broken file is one clear error. Files are written here with the formats' own libraries
// (niftilib's header structs, libtiff, GDCM), so the readers are checked against the writers.
#include "test_support.hpp"

#include <interfero/io/dicom.hpp>
#include <interfero/io/nifti.hpp>
#include <interfero/io/tiff.hpp>
#include <interfero/io/volume_io.hpp>

#include <gdcmImageWriter.h>
#include <gdcmUIDs.h>
#include <nifti2_io.h>
#include <tiffio.h>
#include <zlib.h>

#include <cstring>
#include <fstream>

using namespace interfero;
namespace fs = std::filesystem;

namespace {

void write_file(const fs::path& p, const std::vector<std::byte>& b) {
  std::ofstream(p, std::ios::binary).write(reinterpret_cast<const char*>(b.data()), std::streamsize(b.size()));
}

std::vector<std::byte> read_file(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  std::vector<char> c((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  std::vector<std::byte> b(c.size());
  std::memcpy(b.data(), c.data(), c.size());
  return b;
}

// A NIfTI-1 single file: int16 data 0..n-1, pixdim 0.5 0.75 2 mm, optional scaling.
std::vector<std::byte> nifti1(int nx, int ny, int nz, float slope = 0, float inter = 0, bool swap = false) {
  nifti_1_header h{};
  h.sizeof_hdr = 348;
  h.dim[0] = 3;
  h.dim[1] = short(nx);
  h.dim[2] = short(ny);
  h.dim[3] = short(nz);
  h.datatype = DT_INT16;
  h.bitpix = 16;
  h.pixdim[0] = 1;
  h.pixdim[1] = 0.5f;
  h.pixdim[2] = 0.75f;
  h.pixdim[3] = 2.0f;
  h.vox_offset = 352;
  h.scl_slope = slope;
  h.scl_inter = inter;
  h.xyzt_units = NIFTI_UNITS_MM;
  std::memcpy(h.magic, "n+1\0", 4);
  if (swap) nifti_swap_as_nifti1(&h);
  std::vector<std::byte> b(352);
  std::memcpy(b.data(), &h, sizeof h);
  for (int i = 0; i < nx * ny * nz; ++i) {
    uint16_t v = uint16_t(int16_t(i - 3));
    if (swap) v = __builtin_bswap16(v);
    const auto* p = reinterpret_cast<const std::byte*>(&v);
    b.insert(b.end(), p, p + 2);
  }
  return b;
}

// The same NIfTI-1 file (nifti1()'s bytes) gzip-compressed.
void write_gzip(const fs::path& p, const std::vector<std::byte>& b) {
  gzFile gz = gzopen(p.c_str(), "wb");
  gzwrite(gz, b.data(), unsigned(b.size()));
  gzclose(gz);
}

// The same as a .hdr/.img pair: magic "ni1", vox_offset 0, the data in STEM.img.
void write_pair(const fs::path& dir, const std::string& stem, const std::vector<std::byte>& b) {
  auto hdr = std::vector<std::byte>(b.begin(), b.begin() + 348);
  std::memcpy(hdr.data() + 344, "ni1\0", 4);
  float zero = 0;
  std::memcpy(hdr.data() + 108, &zero, 4);
  write_file(dir / (stem + ".hdr"), hdr);
  write_file(dir / (stem + ".img"), std::vector<std::byte>(b.begin() + 352, b.end()));
}

// A multi-page TIFF of `pages` w x h pages, sample value (page * 1000 + y * w + x).
template <class T>
void write_tiff(const fs::path& p, int w, int h, int pages, uint16_t format, bool tiled = false,
                const char* description = nullptr, float res = 0, bool deflate_odd_pages = true) {
  TIFF* t = TIFFOpen(p.c_str(), "w");
  REQUIRE(t);
  for (int k = 0; k < pages; ++k) {
    TIFFSetField(t, TIFFTAG_IMAGEWIDTH, uint32_t(w));
    TIFFSetField(t, TIFFTAG_IMAGELENGTH, uint32_t(h));
    TIFFSetField(t, TIFFTAG_BITSPERSAMPLE, uint16_t(8 * sizeof(T)));
    TIFFSetField(t, TIFFTAG_SAMPLESPERPIXEL, uint16_t(1));
    TIFFSetField(t, TIFFTAG_SAMPLEFORMAT, format);
    TIFFSetField(t, TIFFTAG_PHOTOMETRIC, PHOTOMETRIC_MINISBLACK);
    TIFFSetField(t, TIFFTAG_PLANARCONFIG, PLANARCONFIG_CONTIG);
    TIFFSetField(t, TIFFTAG_COMPRESSION, k % 2 && deflate_odd_pages ? COMPRESSION_ADOBE_DEFLATE : COMPRESSION_NONE);
    if (description) TIFFSetField(t, TIFFTAG_IMAGEDESCRIPTION, description);
    if (res > 0) {
      TIFFSetField(t, TIFFTAG_XRESOLUTION, res);
      TIFFSetField(t, TIFFTAG_YRESOLUTION, res);
      TIFFSetField(t, TIFFTAG_RESOLUTIONUNIT, uint16_t(description ? RESUNIT_NONE : RESUNIT_CENTIMETER));
    }
    std::vector<T> img(size_t(w) * h);
    for (int i = 0; i < w * h; ++i) img[size_t(i)] = T(k * 1000 + i);
    if (tiled) {
      TIFFSetField(t, TIFFTAG_TILEWIDTH, uint32_t(16));
      TIFFSetField(t, TIFFTAG_TILELENGTH, uint32_t(16));
      std::vector<T> tile(16 * 16);
      for (int y = 0; y < h; y += 16)
        for (int x = 0; x < w; x += 16) {
          std::fill(tile.begin(), tile.end(), T(0));
          for (int r = 0; r < 16 && y + r < h; ++r)
            for (int c = 0; c < 16 && x + c < w; ++c) tile[size_t(r * 16 + c)] = img[size_t((y + r) * w + x + c)];
          REQUIRE(TIFFWriteTile(t, tile.data(), uint32_t(x), uint32_t(y), 0, 0) >= 0);
        }
    } else {
      TIFFSetField(t, TIFFTAG_ROWSPERSTRIP, uint32_t(3));
      for (int y = 0; y < h; ++y) REQUIRE(TIFFWriteScanline(t, img.data() + size_t(y) * w, uint32_t(y), 0) >= 0);
    }
    TIFFWriteDirectory(t);
  }
  TIFFClose(t);
}

// One CT slice: int16 pixels (slice * 100 + y * w + x), rescale slope 2, intercept -1000.
void write_dicom(const fs::path& p, int w, int h, double z, int slice, double slope = 2.0) {
  gdcm::ImageWriter wr;
  gdcm::Image& im = wr.GetImage();
  im.SetNumberOfDimensions(2);
  im.SetDimension(0, unsigned(w));
  im.SetDimension(1, unsigned(h));
  im.SetPhotometricInterpretation(gdcm::PhotometricInterpretation::MONOCHROME2);
  im.SetPixelFormat(gdcm::PixelFormat(gdcm::PixelFormat::INT16));
  const double spacing[3] = {0.7, 0.8, 1.0}, origin[3] = {-10, 20, z}, dirs[6] = {1, 0, 0, 0, 1, 0};
  im.SetSpacing(spacing);
  for (unsigned a = 0; a < 3; ++a) im.SetOrigin(a, origin[a]);  // (the array form keeps only two for a 2D image)
  im.SetDirectionCosines(dirs);
  im.SetSlope(slope);
  im.SetIntercept(-1000);
  std::vector<int16_t> px(size_t(w) * h);
  for (int i = 0; i < w * h; ++i) px[size_t(i)] = int16_t(slice * 100 + i);
  gdcm::DataElement de(gdcm::Tag(0x7fe0, 0x0010));
  de.SetByteValue(reinterpret_cast<const char*>(px.data()), uint32_t(px.size() * 2));
  im.SetDataElement(de);
  gdcm::DataElement sop(gdcm::Tag(0x0008, 0x0016));
  const char* uid = gdcm::UIDs::GetUIDString(gdcm::UIDs::CTImageStorage);
  sop.SetByteValue(uid, uint32_t(std::strlen(uid)));
  wr.GetFile().GetDataSet().Insert(sop);
  wr.SetFileName(p.c_str());
  REQUIRE(wr.Write());
}

}  // namespace

TEST_CASE("NIfTI-1 and -2: dims, pixdim spacing in mm, scl_slope/inter, byte order, .nii.gz, pairs", "[nifti]") {
  auto dir = test::scratch_dir("nifti");
  auto b = nifti1(3, 4, 5);
  write_file(dir / "a.nii", b);
  io::VolumeFileInfo fi;
  auto v = io::open_volume(dir / "a.nii", &fi);
  REQUIRE(v.ok());
  CHECK(fi.format == "NIfTI");
  CHECK(v->dims == std::array<int64_t, 3>{3, 4, 5});
  CHECK(v->spacing == std::array<double, 3>{0.5, 0.75, 2.0});
  CHECK(v->unit == "mm");
  CHECK(v->type == scene::VoxelType::F32);  // int16 is signed: float32
  CHECK(v->value(0) == -3);
  CHECK(v->value(59) == 56);
  // Scaling and the other byte order.
  auto s = io::read_nifti(nifti1(3, 4, 5, 2.0f, 10.0f, true), "s.nii");
  REQUIRE(s.ok());
  CHECK(s->value(0) == 2 * -3 + 10);
  CHECK(s->value(59) == 2 * 56 + 10);
  // gzip
  write_gzip(dir / "a.nii.gz", b);
  auto g = io::open_volume(dir / "a.nii.gz");
  REQUIRE(g.ok());
  CHECK(g->data == v->data);
  // A .hdr/.img pair: magic "ni1", data in the .img from offset 0.
  write_pair(dir, "p", b);
  auto p = io::open_volume(dir / "p.hdr");
  REQUIRE(p.ok());
  CHECK(p->data == v->data);
  // NIfTI-2 through niftilib's converter: a float64 volume.
  nifti_2_header h2{};
  h2.sizeof_hdr = 540;
  std::memcpy(h2.magic, "n+2\0\r\n\032\n", 8);
  h2.dim[0] = 3;
  h2.dim[1] = 2;
  h2.dim[2] = 2;
  h2.dim[3] = 2;
  h2.datatype = DT_FLOAT64;
  h2.bitpix = 64;
  h2.pixdim[1] = h2.pixdim[2] = h2.pixdim[3] = 0.001;
  h2.vox_offset = 544;
  h2.xyzt_units = NIFTI_UNITS_METER;
  std::vector<std::byte> n2(544);
  std::memcpy(n2.data(), &h2, sizeof h2);
  for (int i = 0; i < 8; ++i) {
    const double d = 0.25 * i;
    const auto* q = reinterpret_cast<const std::byte*>(&d);
    n2.insert(n2.end(), q, q + 8);
  }
  auto v2 = io::read_nifti(n2, "v2.nii");
  REQUIRE(v2.ok());
  CHECK(v2->unit == "m");
  CHECK(v2->spacing[0] == Approx(0.001));
  CHECK(v2->value(7) == 1.75);
}

TEST_CASE("NIfTI: bad headers are one clear error", "[nifti]") {
  auto b = nifti1(3, 4, 5);
  auto t = io::read_nifti(std::span(b).first(400), "t.nii");
  REQUIRE_FALSE(t.ok());
  CHECK_THAT(t.error().message, Catch::Contains("truncated"));
  auto huge = b;
  const short big = 32767;
  for (int a = 1; a <= 3; ++a) std::memcpy(huge.data() + 40 + 2 * a, &big, 2);  // 32767^3 int16 from 472 bytes
  CHECK_THAT(io::read_nifti(huge, "h.nii").error().message, Catch::Contains("truncated"));
  auto dt = b;
  const short complex64 = DT_COMPLEX64;
  std::memcpy(dt.data() + 70, &complex64, 2);
  CHECK_THAT(io::read_nifti(dt, "c.nii").error().message, Catch::Contains("not supported"));
  auto bp = b;
  const short bits = 8;
  std::memcpy(bp.data() + 72, &bits, 2);
  CHECK_THAT(io::read_nifti(bp, "b.nii").error().message, Catch::Contains("bitpix"));
  auto off = b;
  const float vo = 1e20f;
  std::memcpy(off.data() + 108, &vo, 4);
  CHECK_FALSE(io::read_nifti(off, "o.nii").ok());
  auto neg = b;
  const short minus = -4;
  std::memcpy(neg.data() + 42, &minus, 2);
  CHECK_THAT(io::read_nifti(neg, "n.nii").error().message, Catch::Contains("not a valid voxel count"));
  // A CIFTI file uses the container for a matrix over brain structures: refused, saying so.
  auto cifti = b;
  const short dense_connectivity = 3001;
  std::memcpy(cifti.data() + 68, &dense_connectivity, 2);  // intent_code
  CHECK_THAT(io::read_nifti(cifti, "x.dconn.nii").error().message,
             Catch::Contains("a CIFTI file (NIfTI intent code 3001)") && Catch::Contains("not a spatial volume"));
}

TEST_CASE("TIFF: multi-page stacks, 8/16/32-bit and float, tiled, compressed, ImageJ spacing", "[tiff]") {
  auto dir = test::scratch_dir("tiff");
  write_tiff<uint16_t>(dir / "u16.tif", 20, 10, 4, SAMPLEFORMAT_UINT, false, nullptr, 100.0f);
  io::VolumeFileInfo fi;
  auto v = io::open_volume(dir / "u16.tif", &fi);
  REQUIRE(v.ok());
  CHECK(fi.format == "TIFF");
  CHECK(v->dims == std::array<int64_t, 3>{20, 10, 4});
  CHECK(v->type == scene::VoxelType::U16);
  CHECK(v->value(0) == 0);
  CHECK(v->value(3 * 200 + 199) == 3199);  // a deflate-compressed page
  CHECK(v->unit == "mm");
  CHECK(v->spacing[0] == Approx(0.1));  // 100 pixels per centimetre

  write_tiff<float>(dir / "f.tif", 33, 17, 3, SAMPLEFORMAT_IEEEFP, true,
                    "ImageJ=1.53t\nimages=3\nslices=3\nunit=micron\nspacing=2.5\n", 4.0f);
  auto f = io::open_volume(dir / "f.tif");
  REQUIRE(f.ok());
  CHECK(f->type == scene::VoxelType::F32);
  CHECK(f->value(2 * 33 * 17 + 16 * 33 + 32) == 2000 + 16 * 33 + 32);  // tiled, the last tile's corner
  CHECK(f->unit == "um");
  CHECK(f->spacing == std::array<double, 3>{0.25, 0.25, 2.5});

  write_tiff<uint8_t>(dir / "u8.tif", 8, 8, 2, SAMPLEFORMAT_UINT);
  auto u8 = io::open_volume(dir / "u8.tif");
  REQUIRE(u8.ok());
  CHECK(u8->type == scene::VoxelType::U8);
  CHECK(u8->unit == "voxel");

  // A folder of single-page slices, in natural order (s2 before s10).
  auto slices = dir / "slices";
  fs::create_directories(slices);
  for (int k : {1, 2, 10}) write_tiff<int16_t>(slices / ("s" + std::to_string(k) + ".tif"), 5, 5, 1, SAMPLEFORMAT_INT);
  { std::ofstream(slices / "notes.txt") << "not a slice"; }
  auto st = io::open_volume(slices);
  REQUIRE(st.ok());
  CHECK(st->dims[2] == 3);
}

// A little-endian TIFF as ImageJ writes a stack: every page's directory first, then the pages'
// samples one after another, uncompressed, one strip a page (libtiff writes a page's directory after
// its samples, so its stacks are never contiguous). uint16 samples page * 1000 + i.
static std::vector<std::byte> contiguous_tiff(int w, int h, int pages) {
  std::vector<std::byte> b;
  auto put = [&](uint64_t v, int n) {
    for (int i = 0; i < n; ++i) b.push_back(std::byte((v >> (8 * i)) & 0xff));
  };
  constexpr int kEntries = 9, kIfd = 2 + kEntries * 12 + 4;
  const uint32_t data0 = 8 + uint32_t(pages) * kIfd, page_bytes = uint32_t(w * h * 2);
  b.insert(b.end(), {std::byte('I'), std::byte('I')});
  put(42, 2);
  put(8, 4);
  for (int k = 0; k < pages; ++k) {
    put(kEntries, 2);
    auto entry = [&](uint16_t tag, uint16_t type, uint32_t value) {
      put(tag, 2), put(type, 2), put(1, 4), put(value, 4);
    };
    entry(256, 4, uint32_t(w));
    entry(257, 4, uint32_t(h));
    entry(258, 3, 16);
    entry(259, 3, 1);
    entry(262, 3, 1);
    entry(273, 4, data0 + uint32_t(k) * page_bytes);
    entry(277, 3, 1);
    entry(278, 4, uint32_t(h));
    entry(279, 4, page_bytes);
    put(k + 1 < pages ? 8 + uint32_t(k + 1) * kIfd : 0, 4);
  }
  for (int k = 0; k < pages; ++k)
    for (int i = 0; i < w * h; ++i) put(uint64_t(k * 1000 + i), 2);
  return b;
}

TEST_CASE("large NIfTI and TIFF files: used in place where their samples lie as kept, else decoded through the cache; "
          "the voxels are the same as read whole",
          "[nifti][tiff]") {
  auto dir = test::scratch_dir("formats_large");
  io::VolumeReadOptions map_all;
  map_all.map_above = 1;  // every file is "large"
  map_all.cache_dir = dir / "cache";
  auto b = nifti1(6, 5, 7);
  write_file(dir / "a.nii", b);  // int16: converted, so decoded
  write_file(dir / "s.nii", nifti1(6, 5, 7, 2.0f, 10.0f, true));  // scaled, the other byte order
  write_gzip(dir / "a.nii.gz", b);
  write_pair(dir, "p", b);
  // uint16 as kept: in place, at vox_offset.
  auto u = b;
  const int16_t dt = DT_UINT16;
  std::memcpy(u.data() + 70, &dt, 2);
  write_file(dir / "u.nii", u);
  // uint16 in the other byte order: kept as uint16, but not usable as it lies.
  auto ub = nifti1(6, 5, 7, 0, 0, true);
  const int16_t dt_swapped = int16_t(__builtin_bswap16(uint16_t(DT_UINT16)));
  std::memcpy(ub.data() + 70, &dt_swapped, 2);
  write_file(dir / "ub.nii", ub);
  write_tiff<uint16_t>(dir / "mixed.tif", 20, 10, 4, SAMPLEFORMAT_UINT);    // deflate on odd pages
  write_tiff<float>(dir / "tiled.tif", 33, 17, 3, SAMPLEFORMAT_IEEEFP, true);
  write_file(dir / "imagej.tif", contiguous_tiff(9, 7, 5));
  write_tiff<uint16_t>(dir / "interleaved.tif", 9, 7, 5, SAMPLEFORMAT_UINT, false, nullptr, 0, false);
  struct Case {
    const char* name;
    bool in_place;
  };
  for (const Case& c : {Case{"a.nii", false}, Case{"s.nii", false}, Case{"a.nii.gz", false}, Case{"p.hdr", false},
                        Case{"u.nii", true}, Case{"ub.nii", false}, Case{"mixed.tif", false}, Case{"tiled.tif", false}, Case{"imagej.tif", true},
                        Case{"interleaved.tif", false}}) {
    auto whole = io::open_volume(dir / c.name);
    REQUIRE(whole.ok());
    REQUIRE(whole->data.size() > 0);
    for (int pass = 0; pass < 2; ++pass) {
      INFO(c.name << " pass " << pass);
      io::VolumeFileInfo fi;
      auto big = io::open_volume(dir / c.name, &fi, nullptr, map_all);
      REQUIRE(big.ok());
      REQUIRE(big->mapped);
      CHECK(big->data.empty());
      REQUIRE_FALSE(fi.notes.empty());
      CHECK_THAT(fi.notes.back(), Catch::Contains(c.in_place                ? "is mapped, not read"
                                                  : pass == 0 ? "decoded once into"
                                                              : "mapped from its decode cache"));
      CHECK(big->dims == whole->dims);
      CHECK(big->type == whole->type);
      CHECK(big->spacing == whole->spacing);
      CHECK(big->unit == whole->unit);
      for (uint64_t i = 0; i < whole->voxel_count(); ++i) REQUIRE(big->value(i) == whole->value(i));
    }
  }
  // A damaged stream is one error, and leaves no cache behind that a later open would take.
  {
    auto gz = read_file(dir / "a.nii.gz");
    gz.resize(gz.size() / 2);
    write_file(dir / "cut.nii.gz", gz);
  }
  auto cut = io::open_volume(dir / "cut.nii.gz", nullptr, nullptr, map_all);
  REQUIRE_FALSE(cut.ok());
  CHECK_THAT(cut.error().message, Catch::Contains("cut.nii.gz") && Catch::Contains("gzip data"));
  for (const auto& e : fs::directory_iterator(dir / "cache")) {
    CHECK((e.path().extension() == ".voxels" || e.path().extension() == ".sum"));
    CHECK(e.path().filename().string().rfind("cut.nii.gz", 0) == std::string::npos);
  }
}

TEST_CASE("TIFF: mismatched pages, colour and truncated files are one clear error", "[tiff]") {
  auto dir = test::scratch_dir("tiff-bad");
  auto slices = dir / "mixed";
  fs::create_directories(slices);
  write_tiff<uint16_t>(slices / "a.tif", 5, 5, 1, SAMPLEFORMAT_UINT);
  write_tiff<uint16_t>(slices / "b.tif", 6, 5, 1, SAMPLEFORMAT_UINT);
  auto m = io::open_volume(slices);
  REQUIRE_FALSE(m.ok());
  CHECK_THAT(m.error().message, Catch::Contains("unlike the first page"));
  write_tiff<uint16_t>(dir / "full.tif", 64, 64, 2, SAMPLEFORMAT_UINT);
  auto bytes = read_file(dir / "full.tif");
  bytes.resize(bytes.size() / 3);
  auto t = io::read_tiff_stack({{"cut.tif", bytes}}, "cut.tif");
  REQUIRE_FALSE(t.ok());
  CHECK_THAT(t.error().message, Catch::Contains("cut.tif"));
  // RGB
  TIFF* rgb = TIFFOpen((dir / "rgb.tif").c_str(), "w");
  TIFFSetField(rgb, TIFFTAG_IMAGEWIDTH, uint32_t(2));
  TIFFSetField(rgb, TIFFTAG_IMAGELENGTH, uint32_t(2));
  TIFFSetField(rgb, TIFFTAG_BITSPERSAMPLE, uint16_t(8));
  TIFFSetField(rgb, TIFFTAG_SAMPLESPERPIXEL, uint16_t(3));
  TIFFSetField(rgb, TIFFTAG_PHOTOMETRIC, PHOTOMETRIC_RGB);
  TIFFSetField(rgb, TIFFTAG_PLANARCONFIG, PLANARCONFIG_CONTIG);
  uint8_t row[6] = {};
  TIFFWriteScanline(rgb, row, 0, 0);
  TIFFWriteScanline(rgb, row, 1, 0);
  TIFFClose(rgb);
  CHECK_THAT(io::open_volume(dir / "rgb.tif").error().message, Catch::Contains("samples per pixel"));
}

TEST_CASE("DICOM: a series sorted by position, rescale to float, spacing from the headers", "[dicom]") {
  auto dir = test::scratch_dir("dicom");
  // Written out of order, named so that name order is not position order either.
  const double zs[4] = {3.5, -1.0, 2.0, 0.5};
  for (int k = 0; k < 4; ++k) write_dicom(dir / ("img" + std::to_string(k) + ".dcm"), 6, 4, zs[k], k);
  io::VolumeFileInfo fi;
  auto v = io::open_volume(dir, &fi);
  INFO((v.ok() ? "" : v.error().message));
  REQUIRE(v.ok());
  CHECK(fi.format == "DICOM");
  CHECK(v->dims == std::array<int64_t, 3>{6, 4, 4});
  CHECK(v->unit == "mm");
  CHECK(v->spacing[0] == Approx(0.7));
  CHECK(v->spacing[1] == Approx(0.8));
  CHECK(v->spacing[2] == Approx(1.5));  // positions -1, 0.5, 2, 3.5
  CHECK(v->type == scene::VoxelType::F32);
  // Slice 0 of the volume is the file at z = -1 (written as slice 1): 2 * (100 + i) - 1000.
  CHECK(v->value(0) == 2 * 100 - 1000);
  CHECK(v->value(3 * 24 + 23) == 2 * (0 * 100 + 23) - 1000);  // z = 3.5 is file 0
  // One file opened alone.
  auto one = io::open_volume(dir / "img2.dcm");
  REQUIRE(one.ok());
  CHECK(one->dims[2] == 1);
}

TEST_CASE("DICOM: duplicate positions, mismatched slices, non-DICOM bytes are one clear error", "[dicom]") {
  auto dir = test::scratch_dir("dicom-bad");
  write_dicom(dir / "a.dcm", 6, 4, 1.0, 0);
  write_dicom(dir / "b.dcm", 6, 4, 1.0, 1);
  auto d = io::open_volume(dir);
  REQUIRE_FALSE(d.ok());
  CHECK_THAT(d.error().message, Catch::Contains("same position"));
  auto dir2 = test::scratch_dir("dicom-bad2");
  write_dicom(dir2 / "a.dcm", 6, 4, 1.0, 0);
  write_dicom(dir2 / "b.dcm", 7, 4, 2.0, 1);
  CHECK_THAT(io::open_volume(dir2).error().message, Catch::Contains("pixels of another type"));
  auto bytes = read_file(dir / "a.dcm");
  bytes.resize(bytes.size() / 2);
  auto t = io::read_dicom_series({{"cut.dcm", bytes}}, "cut");
  REQUIRE_FALSE(t.ok());
  CHECK_THAT(t.error().message, Catch::Contains("cut.dcm"));
  std::vector<std::byte> junk(300);
  std::memcpy(junk.data() + 128, "DICM", 4);
  CHECK_FALSE(io::read_dicom_series({{"junk.dcm", junk}}, "junk").ok());
}

TEST_CASE("DICOM: the fuzzer's findings are one clear error, not an abort or an overflow", "[dicom]") {
  // 1-11 each aborted inside GDCM (an assertion), overflowed its raw codec, or made it allocate
  // gigabytes, when GDCM decoded every file; native pixel data is ours to decode now, and our own
  // walk refuses them (most for tags out of order: a damaged tag). 12 and 13 are compressed (JPEG
  // lossless, RLE) with damaged pixel data: GDCM's codec asserts (12) or crashes (13, SIGSEGV) in
  // the decoder's process, which only that process stops.
  for (int k : {1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13}) {
    const auto file = test::source_dir() / "fuzz/corpus/dicom" / ("regression-" + std::to_string(k) + ".dcm");
    auto bytes = read_file(file);
    REQUIRE(bytes.size() > 132);
    auto v = io::read_dicom_series({{file.string(), bytes}}, file.string());
    INFO(file.string() << ": " << (v.ok() ? "read" : v.error().message));
    REQUIRE_FALSE(v.ok());
    if (k >= 12) CHECK_THAT(v.error().message, Catch::Contains("GDCM aborted while decoding it"));
  }
}
