// DICOM as real files are written: our element walk must never be stricter than GDCM, the library
// that decodes them. A differential test: variants of one valid MR slice (explicit VR little
// endian, 16-bit MONOCHROME2), each written byte by byte here, go through GDCM alone (in a child
// process, as its assertions may abort) and through io::read_dicom_series. Every variant GDCM
// decodes to the base image's pixels we must read to the same voxels; we refuse only what GDCM
// refuses too, or what the walk refuses as unsafe (a length GDCM would believe beyond the file).
// GDCM refuses or aborts on some padding variants that other readers take; we read those too.
#include "test_support.hpp"

#include <zlib.h>

#include <interfero/io/dicom.hpp>
#include <interfero/io/volume_io.hpp>

#include <gdcmImageChangeTransferSyntax.h>
#include <gdcmImageReader.h>
#include <gdcmImageWriter.h>
#include <gdcmTrace.h>

#include <csignal>
#include <cstring>
#include <fstream>
#include <functional>
#include <sstream>
#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>

using namespace interfero;
namespace fs = std::filesystem;

namespace {

using Bytes = std::vector<uint8_t>;

constexpr int kW = 6, kH = 4;  // (an even width: YBR_FULL_422 subsamples pixel pairs)

// Element writer, little endian (big endian with `big`: the tags, lengths and binary values);
// explicit VR unless `vr` is null.
struct Writer {
  Bytes b;
  bool big = false;
  void u16(uint16_t v) {
    if (big) b.push_back(uint8_t(v >> 8)), b.push_back(uint8_t(v));
    else b.push_back(uint8_t(v)), b.push_back(uint8_t(v >> 8));
  }
  void u32(uint32_t v) {
    if (big) u16(uint16_t(v >> 16)), u16(uint16_t(v));
    else u16(uint16_t(v)), u16(uint16_t(v >> 16));
  }
  void raw(const Bytes& v) { b.insert(b.end(), v.begin(), v.end()); }
  void element(uint16_t g, uint16_t e, const char* vr, const Bytes& value, uint32_t length = ~0u - 1) {
    const uint32_t len = length == ~0u - 1 ? uint32_t(value.size()) : length;
    u16(g), u16(e);
    if (!vr) {
      u32(len);
    } else {
      b.push_back(uint8_t(vr[0])), b.push_back(uint8_t(vr[1]));
      const std::string v(vr);
      if (v == "OB" || v == "OW" || v == "SQ" || v == "UN" || v == "UT" || v == "UC" || v == "UR" || v == "OF") {
        u16(0), u32(len);
      } else {
        u16(uint16_t(len));
      }
    }
    // Binary values of 16-bit words (US, OW) in the writer's byte order.
    const std::string v = vr ? vr : "";
    if (big && (v == "US" || v == "OW")) {
      for (size_t i = 0; i + 1 < value.size(); i += 2) b.push_back(value[i + 1]), b.push_back(value[i]);
      return;
    }
    raw(value);
  }
};

Bytes text(std::string s, bool pad = true) {
  if (pad && s.size() % 2) s += ' ';
  return Bytes(s.begin(), s.end());
}
Bytes uid(std::string s, bool pad = true) {
  if (pad && s.size() % 2) s += '\0';
  return Bytes(s.begin(), s.end());
}
Bytes us(uint16_t v) { return {uint8_t(v), uint8_t(v >> 8)}; }

// A segmentation's 0/1 pattern, irregular so that a wrong bit order shows.
std::vector<uint8_t> base_mask() {
  std::vector<uint8_t> m(kW * kH);
  for (int i = 0; i < kW * kH; ++i) m[size_t(i)] = uint8_t((i * 7 + i / 3) % 5 < 2);
  return m;
}

// A colour image's stored samples (8-bit): RGB interleaved or planar, or YBR_FULL interleaved
// (from the same RGB by PS3.3 C.7.6.3.1.2's forward transform, rounded).
std::array<double, 3> base_rgb(int i) { return {double((i * 11) % 256), double((i * 29 + 7) % 256), double((i * 53 + 3) % 256)}; }
Bytes base_colour(const std::string& kind) {
  const int n = kW * kH;
  Bytes b(size_t(3 * n));
  for (int i = 0; i < n; ++i) {
    const auto c = base_rgb(i);
    double v[3] = {c[0], c[1], c[2]};
    if (kind.rfind("YBR_FULL", 0) == 0) {
      v[0] = 0.299 * c[0] + 0.587 * c[1] + 0.114 * c[2];
      v[1] = -0.168736 * c[0] - 0.331264 * c[1] + 0.5 * c[2] + 128;
      v[2] = 0.5 * c[0] - 0.418688 * c[1] - 0.081312 * c[2] + 128;
    }
    for (int k = 0; k < 3; ++k) {
      const auto x = uint8_t(std::clamp(std::lround(v[k]), 0L, 255L));
      b[kind == "RGB planar" ? size_t(k * n + i) : size_t(3 * i + k)] = x;
    }
  }
  if (kind == "YBR_FULL_422") {
    // Pairs of pixels share their chroma (the pair's first's): Y1 Y2 Cb Cr, two bytes a pixel.
    Bytes sub(size_t(2 * n));
    for (int i = 0; i < n; i += 2) {
      sub[size_t(2 * i)] = b[size_t(3 * i)];
      sub[size_t(2 * i + 1)] = b[size_t(3 * (i + 1))];
      sub[size_t(2 * i + 2)] = b[size_t(3 * i + 1)];
      sub[size_t(2 * i + 3)] = b[size_t(3 * i + 2)];
    }
    return sub;
  }
  return b;
}

std::vector<int16_t> base_pixels() {
  std::vector<int16_t> px(kW * kH);
  for (int i = 0; i < kW * kH; ++i) px[size_t(i)] = int16_t(37 * i - 200);
  return px;
}

// The data set through raw deflate (no zlib header), as the deflated transfer syntax stores it.
Bytes raw_deflate(const Bytes& in) {
  z_stream zs{};
  REQUIRE(deflateInit2(&zs, 9, Z_DEFLATED, -15, 8, Z_DEFAULT_STRATEGY) == Z_OK);
  Bytes out(deflateBound(&zs, uLong(in.size())));
  zs.next_in = const_cast<Bytef*>(in.data());
  zs.avail_in = uInt(in.size());
  zs.next_out = out.data();
  zs.avail_out = uInt(out.size());
  REQUIRE(deflate(&zs, Z_FINISH) == Z_STREAM_END);
  out.resize(out.size() - zs.avail_out);
  deflateEnd(&zs);
  return out;
}

struct Options {
  bool preamble = true;
  bool implicit_meta = false;   // group 0002 in implicit VR (old writers)
  const char* version_vr = "OB";  // (0002,0001)'s VR: "UN" or "OW" is the wrong one old writers used
  bool odd_lengths = false;     // UI and LO values of odd length, unpadded
  bool private_un = false;      // private tags of VR UN, one with a sequence of undefined length
  bool implicit_data = false;   // the data set in implicit VR little endian (1.2.840.10008.1.2)
  bool big_endian = false;      // the data set in explicit VR big endian (1.2.840.10008.1.2.2)
  bool tiff_preamble = false;   // a TIFF header in the preamble ("dual-personality" files)
  bool no_meta = false;         // no preamble and no file meta group: the data set alone (old archives)
  bool one_bit = false;         // BitsAllocated 1: a segmentation, pixels packed eight to a byte
  bool deflated = false;        // deflated explicit VR little endian (1.2.840.10008.1.2.1.99)
  const char* colour = nullptr; // a colour image: "RGB", "RGB planar" or "YBR_FULL" (8-bit samples)
  std::vector<double> frame_z;  // an enhanced multi-frame image: each frame's z in its per-frame groups
  Bytes trailing;               // bytes after the Pixel Data element
};

Bytes make_file(const Options& o) {
  const std::string sop = "1.2.840.10008.5.1.4.1.1.4", inst = "1.2.826.0.1.3680043.2.1125.1.42";
  Writer meta;
  const char* mvr = o.implicit_meta ? nullptr : "UL";
  Writer body;
  auto mel = [&](uint16_t e, const char* vr, const Bytes& v) { body.element(2, e, o.implicit_meta ? nullptr : vr, v); };
  mel(0x0001, o.version_vr, {0, 1});
  mel(0x0002, "UI", uid(sop));
  mel(0x0003, "UI", uid(inst));
  mel(0x0010, "UI", uid(o.implicit_data ? "1.2.840.10008.1.2"
                        : o.big_endian ? "1.2.840.10008.1.2.2"
                        : o.deflated   ? "1.2.840.10008.1.2.1.99"
                                       : "1.2.840.10008.1.2.1"));
  mel(0x0012, "UI", uid("1.2.826.0.1.3680043.2.1143"));
  Bytes len4;
  {
    Writer w;
    w.u32(uint32_t(body.b.size()));
    len4 = w.b;
  }
  meta.element(2, 0, mvr, len4);
  meta.raw(body.b);

  Writer dw;
  dw.big = o.big_endian;
  struct DataSet {
    Writer& w;
    bool implicit;
    void element(uint16_t g, uint16_t e, const char* vr, const Bytes& v, uint32_t length = ~0u - 1) {
      w.element(g, e, implicit ? nullptr : vr, v, length);
    }
    void raw(const Bytes& v) { w.raw(v); }
  } ds{dw, o.implicit_data};
  const bool odd = o.odd_lengths;
  ds.element(0x0008, 0x0016, "UI", uid(sop, !odd));
  ds.element(0x0008, 0x0018, "UI", uid(inst, !odd));
  ds.element(0x0008, 0x0060, "CS", text("MR"));
  ds.element(0x0008, 0x0070, "LO", text("OLD", !odd));  // Manufacturer, 3 bytes when odd
  if (o.private_un) {
    ds.element(0x0009, 0x0010, "LO", text("ACME 1.0"));
    ds.element(0x0009, 0x1001, "UN", {1, 2, 3, 4});
    // A private sequence of undefined length written as UN: its items in implicit VR LE.
    Writer item;
    item.element(0x0009, 0x1003, nullptr, text("XY"));
    Writer seq;
    seq.u16(0xfffe), seq.u16(0xe000), seq.u32(uint32_t(item.b.size()));
    seq.raw(item.b);
    seq.u16(0xfffe), seq.u16(0xe0dd), seq.u32(0);
    ds.element(0x0009, 0x1002, "UN", seq.b, 0xffffffffu);
  }
  ds.element(0x0020, 0x0032, "DS", text("0\\0\\5"));
  ds.element(0x0020, 0x0037, "DS", text("1\\0\\0\\0\\1\\0"));
  const std::string colour = o.colour ? o.colour : "";
  ds.element(0x0028, 0x0002, "US", us(colour.empty() ? 1 : 3));
  ds.element(0x0028, 0x0004, "CS", text(colour.empty() ? "MONOCHROME2" : colour.rfind("YBR", 0) == 0 ? colour : "RGB"));
  if (!colour.empty()) ds.element(0x0028, 0x0006, "US", us(colour == "RGB planar" ? 1 : 0));
  if (!o.frame_z.empty()) ds.element(0x0028, 0x0008, "IS", text(std::to_string(o.frame_z.size())));
  ds.element(0x0028, 0x0010, "US", us(kH));
  ds.element(0x0028, 0x0011, "US", us(kW));
  ds.element(0x0028, 0x0030, "DS", text("0.5\\0.25"));
  const int bits = o.one_bit ? 1 : !colour.empty() ? 8 : 16;
  ds.element(0x0028, 0x0100, "US", us(uint16_t(bits)));
  ds.element(0x0028, 0x0101, "US", us(uint16_t(bits)));
  ds.element(0x0028, 0x0102, "US", us(uint16_t(bits - 1)));
  ds.element(0x0028, 0x0103, "US", us(o.one_bit || !colour.empty() ? 0 : 1));
  if (!o.frame_z.empty()) {
    // Frame k holds the base image plus 1000 k; its position in (5200,9230) > (0020,9113) > (0020,0032).
    Writer items;
    for (double z : o.frame_z) {
      Writer ipp;
      ipp.element(0x0020, 0x0032, "DS", text(fmt::format("0\\0\\{}", z)));
      Writer plane;
      plane.u16(0xfffe), plane.u16(0xe000), plane.u32(uint32_t(ipp.b.size()));
      plane.raw(ipp.b);
      Writer frame;
      frame.element(0x0020, 0x9113, "SQ", plane.b);
      items.u16(0xfffe), items.u16(0xe000), items.u32(uint32_t(frame.b.size()));
      items.raw(frame.b);
    }
    ds.element(0x5200, 0x9230, "SQ", items.b);
    Bytes pixel;
    for (size_t k = 0; k < o.frame_z.size(); ++k) {
      auto px = base_pixels();
      for (auto& v : px) v = int16_t(v + 1000 * int(k));
      const size_t at = pixel.size();
      pixel.resize(at + px.size() * 2);
      std::memcpy(pixel.data() + at, px.data(), px.size() * 2);
    }
    ds.element(0x7fe0, 0x0010, "OW", pixel);
  } else if (!colour.empty()) {
    ds.element(0x7fe0, 0x0010, "OB", base_colour(colour));
  } else if (o.one_bit) {
    // The first pixel in the least significant bit of the first byte; padded to an even length.
    Bytes packed(((kW * kH + 7) / 8 + 1) & ~size_t(1), 0);
    const auto mask = base_mask();
    for (size_t i = 0; i < mask.size(); ++i)
      if (mask[i]) packed[i / 8] = uint8_t(packed[i / 8] | (1u << (i % 8)));
    ds.element(0x7fe0, 0x0010, "OB", packed);
  } else {
    const auto px = base_pixels();
    Bytes pixel(px.size() * 2);
    std::memcpy(pixel.data(), px.data(), pixel.size());
    ds.element(0x7fe0, 0x0010, "OW", pixel);
  }
  ds.raw(o.trailing);

  if (o.deflated) dw.b = raw_deflate(dw.b);
  Bytes file;
  if (o.no_meta) return dw.b;  // the data set alone
  if (o.preamble) {
    file.assign(128, 0);
    if (o.tiff_preamble) {
      // A little-endian TIFF header whose first IFD is at byte 8: what TIFF viewers open.
      const uint8_t tiff[8] = {'I', 'I', 42, 0, 8, 0, 0, 0};
      std::copy(tiff, tiff + 8, file.begin());
    }
    file.insert(file.end(), {'D', 'I', 'C', 'M'});
  }
  file.insert(file.end(), meta.b.begin(), meta.b.end());
  file.insert(file.end(), dw.b.begin(), dw.b.end());
  return file;
}

// GDCM alone, in a child process: 1 when it decodes the file to the base image's pixels, 0 when it
// refuses it or decodes something else, -1 when it aborts.
int gdcm_decodes(const fs::path& file) {
  const pid_t pid = fork();
  REQUIRE(pid >= 0);
  if (pid == 0) {
    // (Catch2's handlers would report the child's abort as a failure of the test process.)
    for (int sig : {SIGABRT, SIGSEGV, SIGBUS, SIGFPE, SIGILL}) std::signal(sig, SIG_DFL);
    if (const int null = open("/dev/null", O_WRONLY); null >= 0) dup2(null, 2);
    gdcm::Trace::SetWarning(false);
    gdcm::Trace::SetError(false);
    gdcm::ImageReader r;
    r.SetFileName(file.c_str());
    if (!r.Read()) _exit(10);
    const gdcm::Image& im = r.GetImage();
    const auto want = base_pixels();
    if (im.GetBufferLength() != want.size() * 2) _exit(11);
    std::vector<int16_t> got(want.size());
    if (!im.GetBuffer(reinterpret_cast<char*>(got.data()))) _exit(12);
    _exit(got == want ? 0 : 13);
  }
  int status = 0;
  waitpid(pid, &status, 0);
  if (!WIFEXITED(status)) return -1;
  return WEXITSTATUS(status) == 0 ? 1 : 0;
}

// A file of any image: preamble, an explicit VR little endian meta group naming `ts`, and the
// elements `body` writes (in ascending tag order, in `ts`'s byte order).
Bytes file_with(const std::string& sop, const std::string& ts, const std::function<void(Writer&)>& body) {
  Writer m;
  m.element(2, 0x0001, "OB", {0, 1});
  m.element(2, 0x0002, "UI", uid(sop));
  m.element(2, 0x0003, "UI", uid("1.2.826.0.1.3680043.2.1125.1.43"));
  m.element(2, 0x0010, "UI", uid(ts));
  Writer head;
  head.element(2, 0, "UL", {uint8_t(m.b.size()), uint8_t(m.b.size() >> 8), 0, 0});
  Writer ds;
  ds.big = ts == "1.2.840.10008.1.2.2";
  ds.element(0x0008, 0x0016, "UI", uid(sop));
  body(ds);
  Bytes file(128, 0);
  file.insert(file.end(), {'D', 'I', 'C', 'M'});
  file.insert(file.end(), head.b.begin(), head.b.end());
  file.insert(file.end(), m.b.begin(), m.b.end());
  file.insert(file.end(), ds.b.begin(), ds.b.end());
  return file;
}
fs::path save(const fs::path& dir, const std::string& stem, const Bytes& bytes) {
  const fs::path file = dir / (stem + ".dcm");
  std::ofstream(file, std::ios::binary).write(reinterpret_cast<const char*>(bytes.data()), std::streamsize(bytes.size()));
  return file;
}
// An item of a sequence holding the elements `body` writes.
Bytes item(const std::function<void(Writer&)>& body) {
  Writer in;
  body(in);
  Writer w;
  w.u16(0xfffe), w.u16(0xe000), w.u32(uint32_t(in.b.size()));
  w.raw(in.b);
  return w.b;
}
Bytes words(const std::vector<uint32_t>& v, int bytes) {
  Bytes out;
  for (uint32_t x : v)
    for (int k = 0; k < bytes; ++k) out.push_back(uint8_t(x >> (8 * k)));
  return out;
}
void grey_image(Writer& w, int frames, int alloc, int stored, int high, int repr) {
  w.element(0x0028, 0x0002, "US", us(1));
  w.element(0x0028, 0x0004, "CS", text("MONOCHROME2"));
  if (frames) w.element(0x0028, 0x0008, "IS", text(std::to_string(frames)));
  w.element(0x0028, 0x0010, "US", us(kH));
  w.element(0x0028, 0x0011, "US", us(kW));
  w.element(0x0028, 0x0030, "DS", text("0.5\\0.25"));
  w.element(0x0028, 0x0100, "US", us(uint16_t(alloc)));
  w.element(0x0028, 0x0101, "US", us(uint16_t(stored)));
  w.element(0x0028, 0x0102, "US", us(uint16_t(high)));
  w.element(0x0028, 0x0103, "US", us(uint16_t(repr)));
}

Bytes zeros(size_t n) { return Bytes(n, 0); }
Bytes trailing_padding_element(size_t n) {
  Writer w;
  w.element(0xfffc, 0xfffc, "OB", Bytes(n, 0));
  return w.b;
}
Bytes element_beyond_the_file(uint16_t group) {
  Writer w;
  w.element(group, 0x1010, "OB", {}, 0x7ffffff0u);
  return w.b;
}

}  // namespace

TEST_CASE("DICOM: the element walk is never stricter than GDCM on real-world quirks (differential)", "[dicom]") {
  const fs::path dir = test::scratch_dir("dicom-quirks");
  struct Variant {
    const char* name;
    Options o;
    const char* unsafe = nullptr;  // the walk refuses it, naming this, whatever GDCM does
  };
  auto with = [](auto f) {
    Options o;
    f(o);
    return o;
  };
  const std::vector<Variant> variants = {
      {"base", {}},
      {"zero padding after the pixel data (1 byte)", with([](Options& o) { o.trailing = zeros(1); })},
      {"zero padding after the pixel data (2 bytes)", with([](Options& o) { o.trailing = zeros(2); })},
      {"zero padding after the pixel data (7 bytes)", with([](Options& o) { o.trailing = zeros(7); })},
      {"zero padding after the pixel data (512 bytes)", with([](Options& o) { o.trailing = zeros(512); })},
      {"(FFFC,FFFC) data set trailing padding", with([](Options& o) { o.trailing = trailing_padding_element(64); })},
      {"trailing padding element, then zeros",
       with([](Options& o) {
         o.trailing = trailing_padding_element(16);
         o.trailing.resize(o.trailing.size() + 100, 0);
       })},
      {"text after the pixel data", with([](Options& o) { o.trailing = text("end of file written by a scanner"); })},
      {"no preamble and no DICM marker", with([](Options& o) { o.preamble = false; })},
      {"implicit VR little endian", with([](Options& o) { o.implicit_data = true; })},
      {"implicit VR little endian, zero padding", with([](Options& o) {
         o.implicit_data = true;
         o.trailing = zeros(12);
       })},
      {"no preamble, zero padding", with([](Options& o) {
         o.preamble = false;
         o.trailing = zeros(6);
       })},
      {"odd element lengths (old writers)", with([](Options& o) { o.odd_lengths = true; })},
      {"private tags of VR UN, one a sequence of undefined length", with([](Options& o) { o.private_un = true; })},
      {"file meta group in implicit VR", with([](Options& o) { o.implicit_meta = true; })},
      {"(0002,0001) written as UN", with([](Options& o) { o.version_vr = "UN"; })},
      {"(0002,0001) written as OW", with([](Options& o) { o.version_vr = "OW"; })},
      {"explicit VR big endian", with([](Options& o) { o.big_endian = true; })},
      {"deflated explicit VR little endian", with([](Options& o) { o.deflated = true; })},
      {"deflated, without the preamble", with([](Options& o) {
         o.deflated = true;
         o.preamble = false;
       })},
      {"no File Meta Information (an old archive's data set alone)", with([](Options& o) {
         o.no_meta = true;
         o.implicit_data = true;
       })},
      {"a TIFF header in the preamble", with([](Options& o) { o.tiff_preamble = true; })},
      {"explicit VR big endian, a TIFF header in the preamble", with([](Options& o) {
         o.big_endian = true;
         o.tiff_preamble = true;
       })},
      {"every quirk at once", with([](Options& o) {
         o.preamble = false;
         o.odd_lengths = true;
         o.private_un = true;
         o.trailing = trailing_padding_element(8);
         o.trailing.resize(o.trailing.size() + 3, 0);
       })},
      {"an element after the pixel data that claims 2 GB", with([](Options& o) { o.trailing = element_beyond_the_file(0x7fe1); }),
       "an element longer than the file"},
      // (a tag below the pixel data's after it: the data set has ended, these bytes are not read)
      {"an element out of order after the pixel data that claims 2 GB",
       with([](Options& o) { o.trailing = element_beyond_the_file(0x0009); })},
  };
  int gdcm_read = 0;
  for (const auto& v : variants) {
    INFO(v.name);
    const Bytes bytes = make_file(v.o);
    const fs::path file = dir / (std::to_string(&v - variants.data()) + ".dcm");
    std::ofstream(file, std::ios::binary).write(reinterpret_cast<const char*>(bytes.data()), std::streamsize(bytes.size()));
    const int gdcm = gdcm_decodes(file);
    INFO("GDCM: " << (gdcm == 1 ? "decodes it" : gdcm == 0 ? "refuses it" : "aborts"));
    gdcm_read += gdcm == 1;
    const auto span = std::span(reinterpret_cast<const std::byte*>(bytes.data()), bytes.size());
    auto vol = io::read_dicom_series({{file.string(), span}}, file.string());
    INFO("ours: " << (vol.ok() ? std::string("reads it") : vol.error().message));
    if (v.unsafe) {
      REQUIRE_FALSE(vol.ok());
      CHECK_THAT(vol.error().message, Catch::Contains(v.unsafe));
      continue;
    }
    // Never stricter than GDCM; and every variant here is one real files have, which we read
    // (also where Debian's GDCM alone aborts on the padding or refuses the bytes after the pixels:
    // it is given the data set without them).
    if (gdcm == 1) CHECK(vol.ok());
    REQUIRE(vol.ok());
    // The same voxels (signed 16-bit, read as float32) and the spacing from the header.
    REQUIRE(vol->dims == std::array<int64_t, 3>{kW, kH, 1});
    REQUIRE(vol->type == scene::VoxelType::F32);
    std::vector<float> got(kW * kH);
    std::memcpy(got.data(), vol->data.data(), got.size() * 4);
    const auto want = base_pixels();
    CHECK(got == std::vector<float>(want.begin(), want.end()));
    CHECK(vol->spacing[0] == Approx(0.25));
    CHECK(vol->spacing[1] == Approx(0.5));
    // Content detection finds it too (a file without a preamble only after every other format).
    io::VolumeFileInfo fi;
    auto opened = io::open_volume(file, &fi);
    CHECK(opened.ok());
    CHECK(fi.format == "DICOM");
  }
  // The differential test means something only where GDCM reads most of the variants (with Debian
  // 12's GDCM 3.0.21 not 6 or 7 zero bytes, nor text, nor zeros after a padding element, after the
  // pixel data, nor the lengths beyond the file).
  CHECK(gdcm_read >= 12);
}

TEST_CASE("DICOM: a one-bit segmentation is read as 0/1 bytes, the first pixel in the lowest bit", "[dicom]") {
  const fs::path dir = test::scratch_dir("dicom-one-bit");
  for (bool implicit : {false, true}) {
    INFO((implicit ? "implicit" : "explicit") << " VR");
    Options o;
    o.one_bit = true;
    o.implicit_data = implicit;
    const Bytes bytes = make_file(o);
    const fs::path file = dir / (implicit ? "implicit.dcm" : "explicit.dcm");
    std::ofstream(file, std::ios::binary).write(reinterpret_cast<const char*>(bytes.data()), std::streamsize(bytes.size()));
    auto vol = io::open_volume(file);
    INFO((vol.ok() ? std::string("read") : vol.error().message));
    REQUIRE(vol.ok());
    REQUIRE(vol->dims == std::array<int64_t, 3>{kW, kH, 1});
    REQUIRE(vol->type == scene::VoxelType::U8);
    const auto want = base_mask();
    CHECK(std::vector<uint8_t>(reinterpret_cast<const uint8_t*>(vol->data.data()),
                               reinterpret_cast<const uint8_t*>(vol->data.data()) + want.size()) == want);
  }
}

TEST_CASE("DICOM: colour images as their luminance, or one channel (RGB interleaved and planar, YBR_FULL, YBR_FULL_422)", "[dicom]") {
  const fs::path dir = test::scratch_dir("dicom-colour");
  for (const char* kind : {"RGB", "RGB planar", "YBR_FULL", "YBR_FULL_422"}) {
    INFO(kind);
    Options o;
    o.colour = kind;
    const Bytes bytes = make_file(o);
    std::string stem = kind;
    std::replace(stem.begin(), stem.end(), ' ', '_');
    const fs::path file = dir / (stem + ".dcm");
    std::ofstream(file, std::ios::binary).write(reinterpret_cast<const char*>(bytes.data()), std::streamsize(bytes.size()));
    // The RGB the file holds, as an independent decoder sees it: the stored bytes, and for YBR_FULL
    // the inverse transform of the stored (rounded) values.
    const Bytes stored = base_colour(kind);
    auto rgb = [&](int i) {
      std::array<double, 3> c{};
      if (std::string(kind) == "YBR_FULL_422") {
        const int pair = i / 2 * 2;
        c = {double(stored[size_t(2 * pair + (i - pair))]), double(stored[size_t(2 * pair + 2)]),
             double(stored[size_t(2 * pair + 3)])};
      } else {
        for (int k = 0; k < 3; ++k) c[size_t(k)] = stored[std::string(kind) == "RGB planar" ? size_t(k * kW * kH + i) : size_t(3 * i + k)];
      }
      if (std::string(kind).rfind("YBR_FULL", 0) == 0) {
        const double y = c[0], cb = c[1] - 128, cr = c[2] - 128;
        c = {std::clamp(y + 1.402 * cr, 0.0, 255.0), std::clamp(y - 0.344136 * cb - 0.714136 * cr, 0.0, 255.0),
             std::clamp(y + 1.772 * cb, 0.0, 255.0)};
      }
      return c;
    };
    auto grey = io::open_volume(file);
    INFO((grey.ok() ? std::string("read") : grey.error().message));
    REQUIRE(grey.ok());
    REQUIRE(grey->dims == std::array<int64_t, 3>{kW, kH, 1});
    REQUIRE(grey->type == scene::VoxelType::F32);
    for (int i = 0; i < kW * kH; ++i) {
      const auto c = rgb(i);
      CHECK(grey->value(uint64_t(i)) == Approx(0.2126 * c[0] + 0.7152 * c[1] + 0.0722 * c[2]).margin(1e-3));
    }
    // One channel: the stored type, exactly (after YBR -> RGB, rounded).
    for (int ch = 0; ch < 3; ++ch) {
      auto one = io::open_volume(file, nullptr, nullptr, {ch});
      REQUIRE(one.ok());
      REQUIRE(one->type == scene::VoxelType::U8);
      for (int i = 0; i < kW * kH; ++i) CHECK(one->value(uint64_t(i)) == double(std::lround(rgb(i)[size_t(ch)])));
    }
    auto bad = io::open_volume(file, nullptr, nullptr, {3});
    REQUIRE_FALSE(bad.ok());
    CHECK_THAT(bad.error().message, Catch::Contains("a colour image has 3 (R, G, B)"));
  }
}

TEST_CASE("DICOM: an enhanced multi-frame image is ordered by its per-frame positions", "[dicom]") {
  const fs::path dir = test::scratch_dir("dicom-multiframe");
  Options o;
  o.frame_z = {10.0, 0.0, 5.0, 15.0};  // stored out of order
  const Bytes bytes = make_file(o);
  const fs::path file = dir / "enhanced.dcm";
  std::ofstream(file, std::ios::binary).write(reinterpret_cast<const char*>(bytes.data()), std::streamsize(bytes.size()));
  auto vol = io::open_volume(file);
  INFO((vol.ok() ? std::string("read") : vol.error().message));
  REQUIRE(vol.ok());
  REQUIRE(vol->dims == std::array<int64_t, 3>{kW, kH, 4});
  CHECK(vol->spacing[2] == Approx(5.0));
  CHECK(vol->origin[2] == Approx(0.0));
  // Sorted by z: stored frames 1 (z 0), 2 (z 5), 0 (z 10), 3 (z 15).
  const int stored[4] = {1, 2, 0, 3};
  const auto base = base_pixels();
  for (int k = 0; k < 4; ++k)
    for (int i = 0; i < kW * kH; ++i) {
      INFO("slice " << k << " pixel " << i);
      CHECK(vol->value(uint64_t(k * kW * kH + i)) == double(base[size_t(i)] + 1000 * stored[k]));
    }
}

TEST_CASE("DICOM: the compressed transfer syntaxes GDCM writes decode to the base image's voxels", "[dicom]") {
  // Each lossless syntax, written from the base file by GDCM's own encoder in this process (the same
  // library Debian's gdcmconv is), then read through open_volume, whose decoding runs in the child.
  const fs::path dir = test::scratch_dir("dicom-syntaxes");
  const Bytes base = make_file({});
  const fs::path base_file = dir / "base.dcm";
  std::ofstream(base_file, std::ios::binary).write(reinterpret_cast<const char*>(base.data()), std::streamsize(base.size()));
  gdcm::Trace::SetWarning(false);
  gdcm::Trace::SetError(false);
  struct Syntax {
    const char* name;
    gdcm::TransferSyntax::TSType ts;
  };
  int written = 0;
  for (const Syntax& sx : {Syntax{"RLE lossless", gdcm::TransferSyntax::RLELossless},
                           Syntax{"JPEG lossless (process 14, SV1)", gdcm::TransferSyntax::JPEGLosslessProcess14_1},
                           Syntax{"JPEG-LS lossless", gdcm::TransferSyntax::JPEGLSLossless}}) {
    // (JPEG 2000: the next test, on a larger image; Debian 12's GDCM 3.0.21 crashes encoding this
    // 6x4 one to it, a segmentation fault.)
    INFO(sx.name);
    gdcm::ImageReader reader;
    reader.SetFileName(base_file.string().c_str());
    REQUIRE(reader.Read());
    gdcm::ImageChangeTransferSyntax change;
    change.SetTransferSyntax(gdcm::TransferSyntax(sx.ts));
    change.SetInput(reader.GetImage());
    REQUIRE(change.Change());
    gdcm::ImageWriter writer;
    const fs::path out = dir / (std::to_string(written) + ".dcm");
    writer.SetFileName(out.string().c_str());
    writer.SetFile(reader.GetFile());
    writer.SetImage(change.GetOutput());
    REQUIRE(writer.Write());
    ++written;
    io::VolumeFileInfo fi;
    auto vol = io::open_volume(out, &fi);
    INFO((vol.ok() ? std::string("read") : vol.error().message));
    REQUIRE(vol.ok());
    CHECK(fi.format == "DICOM");
    REQUIRE(vol->dims == std::array<int64_t, 3>{kW, kH, 1});
    const auto want = base_pixels();
    for (int i = 0; i < kW * kH; ++i) CHECK(vol->value(uint64_t(i)) == double(want[size_t(i)]));
  }
  CHECK(written == 3);
}

TEST_CASE("DICOM: native pixel data keeps the bits BitsStored gives, at HighBit, sign-extended when signed", "[dicom]") {
  // Stored values v; the words around them hold overlay bits and noise, which must not show.
  const fs::path dir = test::scratch_dir("dicom-bits-stored");
  std::vector<int> want(kW * kH);
  for (int i = 0; i < kW * kH; ++i) want[size_t(i)] = (i * 173) % 4096 - 2048;  // 12-bit signed
  struct Case {
    const char* name;
    int stored, high, repr;
    const char* ts;
  };
  for (const Case c : {Case{"signed 12 of 16 at bit 11, overlay bits above", 12, 11, 1, "1.2.840.10008.1.2.1"},
                       Case{"unsigned 10 of 16 at bit 13, noise below and above", 10, 13, 0, "1.2.840.10008.1.2.1"},
                       Case{"signed 12 of 16, big endian", 12, 11, 1, "1.2.840.10008.1.2.2"}}) {
    INFO(c.name);
    std::vector<uint32_t> raw, expect;
    for (int i = 0; i < kW * kH; ++i) {
      const int v = c.repr ? want[size_t(i)] : (want[size_t(i)] + 2048) % 1024;
      const int shift = c.high + 1 - c.stored;
      const uint32_t bits = (uint32_t(v) & ((1u << c.stored) - 1)) << shift;
      const uint32_t noise = (0xA5A5u & ~(((1u << c.stored) - 1) << shift)) & 0xffffu;
      raw.push_back(bits | noise);
      expect.push_back(uint32_t(v));
    }
    const Bytes bytes = file_with("1.2.840.10008.5.1.4.1.1.2", c.ts, [&](Writer& w) {
      grey_image(w, 0, 16, c.stored, c.high, c.repr);
      w.element(0x7fe0, 0x0010, "OW", words(raw, 2));
    });
    auto vol = io::open_volume(save(dir, std::to_string(c.stored) + "-" + std::to_string(c.high) + c.ts, bytes));
    INFO((vol.ok() ? std::string("read") : vol.error().message));
    REQUIRE(vol.ok());
    REQUIRE(vol->dims == std::array<int64_t, 3>{kW, kH, 1});
    for (int i = 0; i < kW * kH; ++i) {
      INFO("pixel " << i);
      CHECK(vol->value(uint64_t(i)) == double(c.repr ? int(expect[size_t(i)]) : int(expect[size_t(i)])));
    }
  }
}

TEST_CASE("DICOM: an RT dose is read by us: 32-bit doses times DoseGridScaling, frames at GridFrameOffsetVector", "[dicom]") {
  // RT Dose Storage, uncompressed. Debian 12's GDCM 3.0.21 alone aborts on the one-frame case (an
  // assertion; INFO below), which no longer matters: native pixel data never reaches it.
  const fs::path dir = test::scratch_dir("dicom-rt-dose");
  const std::string sop = "1.2.840.10008.5.1.4.1.1.481.2";
  const double scaling = 1.5e-4;
  struct Case {
    const char* name;
    int frames;
    const char* offsets;
    const char* error = nullptr;
  };
  for (const Case c : {Case{"three frames, relative offsets, descending", 3, "0\\-2.5\\-5"},
                       Case{"three frames, absolute offsets", 3, "20\\17.5\\15"},
                       Case{"one frame", 1, "0"},
                       Case{"two offsets for three frames", 3, "0\\2.5", "GridFrameOffsetVector has 2 offsets for 3 frames"}}) {
    INFO(c.name);
    std::vector<uint32_t> px;
    for (int k = 0; k < c.frames; ++k)
      for (int i = 0; i < kW * kH; ++i) px.push_back(uint32_t(100000 * k + 977 * i));
    const Bytes bytes = file_with(sop, "1.2.840.10008.1.2.1", [&](Writer& w) {
      w.element(0x0008, 0x0060, "CS", text("RTDOSE"));
      w.element(0x0020, 0x0032, "DS", text("-10\\5\\20"));
      w.element(0x0020, 0x0037, "DS", text("1\\0\\0\\0\\1\\0"));
      grey_image(w, c.frames, 32, 32, 31, 0);
      w.element(0x3004, 0x0002, "CS", text("GY"));
      w.element(0x3004, 0x000c, "DS", text(c.offsets));
      w.element(0x3004, 0x000e, "DS", text("1.5e-4"));
      w.element(0x7fe0, 0x0010, "OW", words(px, 4));
    });
    const fs::path file = save(dir, std::to_string(c.frames) + "-" + std::to_string(std::strlen(c.offsets)), bytes);
    const int gdcm = gdcm_decodes(file);  // (its pixels differ from base_pixels: 0 is a read too)
    INFO("GDCM alone: " << (gdcm == -1 ? "aborts" : "returns"));
    auto vol = io::open_volume(file);
    if (c.error) {
      REQUIRE_FALSE(vol.ok());
      CHECK_THAT(vol.error().message, Catch::Contains(c.error));
      continue;
    }
    INFO((vol.ok() ? std::string("read") : vol.error().message));
    REQUIRE(vol.ok());
    REQUIRE(vol->dims == std::array<int64_t, 3>{kW, kH, c.frames});
    REQUIRE(vol->type == scene::VoxelType::F32);
    if (c.frames == 3) {
      // Frames at z 20, 17.5, 15: the volume starts at the last, 2.5 mm apart.
      CHECK(vol->spacing[2] == Approx(2.5));
      CHECK(vol->origin[2] == Approx(15.0));
    }
    CHECK(vol->origin[0] == Approx(-10.0));
    for (int z = 0; z < c.frames; ++z)
      for (int i = 0; i < kW * kH; ++i) {
        const int frame = c.frames - 1 - z;
        INFO("slice " << z << " pixel " << i);
        CHECK(vol->value(uint64_t(z * kW * kH + i)) == Approx((100000.0 * frame + 977.0 * i) * scaling).epsilon(1e-6));
      }
  }
}

TEST_CASE("DICOM: an enhanced object's shared pixel measures, per-frame rescale, and Float Pixel Data", "[dicom]") {
  const fs::path dir = test::scratch_dir("dicom-enhanced");
  SECTION("shared functional groups give the spacing and the orientation; each frame its own rescale") {
    const double slope[3] = {0.5, 2.0, 1.0}, intercept[3] = {-10, 0, 300};
    const double z[3] = {4.0, 0.0, 2.0};
    std::vector<uint32_t> px;
    for (int k = 0; k < 3; ++k)
      for (int i = 0; i < kW * kH; ++i) px.push_back(uint32_t(10 * k + i));
    const Bytes bytes = file_with("1.2.840.10008.5.1.4.1.1.4.1", "1.2.840.10008.1.2.1", [&](Writer& w) {
      w.element(0x0028, 0x0002, "US", us(1));
      w.element(0x0028, 0x0004, "CS", text("MONOCHROME2"));
      w.element(0x0028, 0x0008, "IS", text("3"));
      w.element(0x0028, 0x0010, "US", us(kH));
      w.element(0x0028, 0x0011, "US", us(kW));
      w.element(0x0028, 0x0100, "US", us(16));
      w.element(0x0028, 0x0101, "US", us(16));
      w.element(0x0028, 0x0102, "US", us(15));
      w.element(0x0028, 0x0103, "US", us(0));
      Writer shared;
      shared.raw(item([](Writer& g) {
        g.element(0x0020, 0x9116, "SQ", item([](Writer& o) { o.element(0x0020, 0x0037, "DS", text("1\\0\\0\\0\\1\\0")); }));
        g.element(0x0028, 0x9110, "SQ", item([](Writer& m) {
                    m.element(0x0018, 0x0050, "DS", text("2"));
                    m.element(0x0028, 0x0030, "DS", text("0.3\\0.4"));
                  }));
      }));
      w.element(0x5200, 0x9229, "SQ", shared.b);
      Writer frames;
      for (int k = 0; k < 3; ++k)
        frames.raw(item([&](Writer& g) {
          g.element(0x0020, 0x9113, "SQ", item([&](Writer& p) { p.element(0x0020, 0x0032, "DS", text(fmt::format("1\\2\\{}", z[k]))); }));
          g.element(0x0028, 0x9145, "SQ", item([&](Writer& r) {
                      r.element(0x0028, 0x1052, "DS", text(fmt::format("{}", intercept[k])));
                      r.element(0x0028, 0x1053, "DS", text(fmt::format("{}", slope[k])));
                    }));
        }));
      w.element(0x5200, 0x9230, "SQ", frames.b);
      w.element(0x7fe0, 0x0010, "OW", words(px, 2));
    });
    auto vol = io::open_volume(save(dir, "enhanced", bytes));
    INFO((vol.ok() ? std::string("read") : vol.error().message));
    REQUIRE(vol.ok());
    REQUIRE(vol->dims == std::array<int64_t, 3>{kW, kH, 3});
    CHECK(vol->spacing[0] == Approx(0.4));
    CHECK(vol->spacing[1] == Approx(0.3));
    CHECK(vol->spacing[2] == Approx(2.0));
    CHECK(vol->origin[2] == Approx(0.0));
    const int stored_frame[3] = {1, 2, 0};  // z 0, 2, 4
    for (int s = 0; s < 3; ++s)
      for (int i = 0; i < kW * kH; ++i) {
        const int k = stored_frame[s];
        INFO("slice " << s << " pixel " << i);
        CHECK(vol->value(uint64_t(s * kW * kH + i)) == Approx((10.0 * k + i) * slope[k] + intercept[k]));
      }
  }
  SECTION("Float Pixel Data (7FE0,0008), little and big endian") {
    for (const char* ts : {"1.2.840.10008.1.2.1", "1.2.840.10008.1.2.2"}) {
      INFO(ts);
      std::vector<uint32_t> px;
      for (int i = 0; i < kW * kH; ++i) {
        const float v = -1.25f * float(i) + 0.1f;
        uint32_t u;
        std::memcpy(&u, &v, 4);
        px.push_back(u);
      }
      const bool big = std::string(ts) == "1.2.840.10008.1.2.2";
      Bytes value = words(px, 4);
      if (big)
        for (size_t i = 0; i < value.size(); i += 4) std::reverse(value.begin() + long(i), value.begin() + long(i) + 4);
      const Bytes bytes = file_with("1.2.840.10008.5.1.4.1.1.30", ts, [&](Writer& w) {
        w.element(0x0028, 0x0002, "US", us(1));
        w.element(0x0028, 0x0004, "CS", text("MONOCHROME2"));
        w.element(0x0028, 0x0010, "US", us(kH));
        w.element(0x0028, 0x0011, "US", us(kW));
        w.element(0x0028, 0x0100, "US", us(32));
        w.element(0x7fe0, 0x0008, "OF", value);
      });
      auto vol = io::open_volume(save(dir, big ? "float-be" : "float-le", bytes));
      INFO((vol.ok() ? std::string("read") : vol.error().message));
      REQUIRE(vol.ok());
      REQUIRE(vol->type == scene::VoxelType::F32);
      for (int i = 0; i < kW * kH; ++i) CHECK(vol->value(uint64_t(i)) == double(-1.25f * float(i) + 0.1f));
    }
  }
}

TEST_CASE("DICOM: JPEG 2000 lossless, as GDCM writes it, decodes to the image's voxels", "[dicom]") {
  // A 16x16 image (GDCM's JPEG 2000 encoder crashes on 6x4; 16x16, 64x64, 128x96 encode),
  // written by GDCM in this process, read through open_volume (decoded by GDCM in the child).
  const fs::path dir = test::scratch_dir("dicom-j2k");
  gdcm::Trace::SetWarning(false);
  gdcm::Trace::SetError(false);
  const int w = 16, h = 16;
  gdcm::ImageWriter writer;
  gdcm::Image& im = writer.GetImage();
  im.SetNumberOfDimensions(2);
  im.SetDimension(0, w);
  im.SetDimension(1, h);
  im.SetPhotometricInterpretation(gdcm::PhotometricInterpretation::MONOCHROME2);
  im.SetPixelFormat(gdcm::PixelFormat(gdcm::PixelFormat::INT16));
  std::vector<int16_t> px(size_t(w * h));
  for (int i = 0; i < w * h; ++i) px[size_t(i)] = int16_t((i * 211) % 3001 - 1500);
  gdcm::DataElement de(gdcm::Tag(0x7fe0, 0x0010));
  de.SetByteValue(reinterpret_cast<const char*>(px.data()), uint32_t(px.size() * 2));
  im.SetDataElement(de);
  gdcm::ImageChangeTransferSyntax change;
  change.SetTransferSyntax(gdcm::TransferSyntax(gdcm::TransferSyntax::JPEG2000Lossless));
  change.SetInput(im);
  REQUIRE(change.Change());
  writer.SetImage(change.GetOutput());
  const fs::path out = dir / "j2k.dcm";
  writer.SetFileName(out.string().c_str());
  REQUIRE(writer.Write());
  io::VolumeFileInfo fi;
  auto vol = io::open_volume(out, &fi);
  INFO((vol.ok() ? std::string("read") : vol.error().message));
  REQUIRE(vol.ok());
  REQUIRE(vol->dims == std::array<int64_t, 3>{w, h, 1});
  for (int i = 0; i < w * h; ++i) CHECK(vol->value(uint64_t(i)) == double(px[size_t(i)]));
}
