#include <interfero/io/dicom.hpp>
#include <interfero/io/volume_io.hpp>

#include <gdcmImage.h>
#include <gdcmImageReader.h>
#include <gdcmMediaStorage.h>
#include <gdcmReader.h>
#include <gdcmSequenceOfItems.h>
#include <gdcmTrace.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <optional>
#include <sstream>
#include <streambuf>

#include <cerrno>
#include <csignal>
#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>

#include "samples.hpp"

namespace interfero::io {

namespace {

// A read-only stream over bytes in memory (GDCM reads from a std::istream).
struct MemBuf : std::streambuf {
  explicit MemBuf(std::span<const std::byte> b) {
    char* p = const_cast<char*>(reinterpret_cast<const char*>(b.data()));
    setg(p, p, p + b.size());
  }
  pos_type seekoff(off_type off, std::ios_base::seekdir dir, std::ios_base::openmode) override {
    char* target = (dir == std::ios_base::beg ? eback() : dir == std::ios_base::cur ? gptr() : egptr()) + off;
    if (target < eback() || target > egptr()) return pos_type(off_type(-1));
    setg(eback(), target, egptr());
    return pos_type(target - eback());
  }
  pos_type seekpos(pos_type pos, std::ios_base::openmode m) override { return seekoff(off_type(pos), std::ios_base::beg, m); }
};

struct Slice {
  std::string name;
  unsigned dims[3] = {0, 0, 1};
  detail::Sample sample = detail::Sample::U8;
  detail::Rescale rescale;
  double spacing[3] = {1, 1, 1};
  double origin[3] = {0, 0, 0};
  double cosines[6] = {1, 0, 0, 0, 1, 0};
  double position = 0;  // along the slice normal
  std::vector<std::byte> pixels;
  int colour = 0;  // 1: a colour image's luminance, 2: one of its channels
  int frames_sorted = 0;  // a multi-frame image ordered by its per-frame positions: 1, with uneven gaps 2
};

Result<detail::Sample> sample_for(const gdcm::PixelFormat& pf, const std::string& name) {
  using S = detail::Sample;
  if (pf.GetSamplesPerPixel() != 1 && pf.GetSamplesPerPixel() != 3)
    return input_error(fmt::format("{}: {} samples per pixel; Interfero reads grey-level and colour (3) images", name,
                                   pf.GetSamplesPerPixel()));
  switch (pf.GetScalarType()) {
    case gdcm::PixelFormat::SINGLEBIT:  // unpacked into 0/1 bytes by read_slice
    case gdcm::PixelFormat::UINT8: return S::U8;
    case gdcm::PixelFormat::INT8: return S::I8;
    case gdcm::PixelFormat::UINT12:
    case gdcm::PixelFormat::UINT16: return S::U16;
    case gdcm::PixelFormat::INT12:
    case gdcm::PixelFormat::INT16: return S::I16;
    case gdcm::PixelFormat::UINT32: return S::U32;
    case gdcm::PixelFormat::INT32: return S::I32;
    case gdcm::PixelFormat::FLOAT32: return S::F32;
    case gdcm::PixelFormat::FLOAT64: return S::F64;
    default:
      return input_error(fmt::format("{}: pixel format {} is not supported", name, pf.GetScalarTypeAsString()));
  }
}

// The element structure walked before GDCM sees the bytes: Debian's GDCM trusts declared lengths
// (a 1 KB file declaring a 2.9 GB element makes it allocate that) and asserts on malformed file
// meta information (both found by fuzzing). Every defined length must fit inside its parent, every
// VR be a DICOM VR, undefined lengths only where the standard allows them, nesting bounded.
class ElementWalker {
 public:
  explicit ElementWalker(std::span<const std::byte> b, std::string name) : b_(b), name_(std::move(name)) {}

  // The end of the data set: the file's size, or where padding after the top-level Pixel Data
  // starts (GDCM is then given the bytes before it: Debian's aborts on some zero padding, e.g. 6 or
  // 7 bytes of it, and refuses text there, where other readers read the image).
  Result<size_t> walk_file() {
    size_t pos = 132;
    // File meta information: group 0002, explicit VR little endian by the standard; old writers
    // wrote it in implicit VR, which GDCM reads too (an element whose VR bytes are not a VR).
    // GDCM reads the group by its declared length (0002,0000): it must end where the elements do.
    std::string ts;
    uint64_t group_end = 0;
    while (pos + 8 <= b_.size() && u16(pos, false) == 0x0002) {
      const uint16_t elem = u16(pos + 2, false);
      const char v0 = char(b_[pos + 4]), v1 = char(b_[pos + 5]);
      const bool implicit_meta = !is_vr(v0, v1);
      IFO_TRY(len, element_header(pos, !implicit_meta, false));
      if (len.length == kUndefined) return bad("a file meta element of undefined length");
      // A meta element in the wrong VR (old writers) is read by its length like any other: GDCM
      // reads such files, and where its meta reader asserts on one (fuzzing found some) that
      // happens in the decoder's process, as one error line. Only a sequence has no place here.
      if (!implicit_meta && v0 == 'S' && v1 == 'Q') return bad("a sequence in the file meta information");
      if (elem == 0x0000) {
        if (len.length != 4) return bad("a malformed meta group length");
        group_end = pos + 4 + uint64_t(u32(pos, false));
      }
      if (elem == 0x0010) ts = std::string(reinterpret_cast<const char*>(b_.data() + pos), len.length);
      pos += len.length;
    }
    if (group_end != 0 && group_end != pos) return bad("the file meta group length disagrees with its elements");
    if (pos >= b_.size()) return bad("no data set after the file meta information");
    while (!ts.empty() && (ts.back() == '\0' || ts.back() == ' ')) ts.pop_back();
    if (ts == "1.2.840.10008.1.2.1.99") return input_error(fmt::format("{}: deflated DICOM is not supported", name_));
    // Without a transfer syntax GDCM guesses the byte order from the data (and then believes
    // lengths this walk never checked): a file must name one the standard defines.
    const bool known = ts == "1.2.840.10008.1.2" || ts == "1.2.840.10008.1.2.1" || ts == "1.2.840.10008.1.2.2" ||
                       ts.rfind("1.2.840.10008.1.2.4.", 0) == 0 || ts == "1.2.840.10008.1.2.5";
    if (!known) return bad(ts.empty() ? "no transfer syntax" : "an unknown transfer syntax '" + ts + "'");
    const bool explicit_vr = ts != "1.2.840.10008.1.2";
    const bool big = ts == "1.2.840.10008.1.2.2";
    // GDCM also switches byte order when the first tag looks swapped: it must not.
    if (b_.size() - pos >= 2) {
      const uint16_t g = u16(pos, big), swapped = __builtin_bswap16(g);
      if (g > 0x00ff && swapped <= 0x00ff && g != 0xfffe)
        return bad("the data set's byte order disagrees with its transfer syntax");
    }
    IFO_TRY_STATUS(walk(pos, b_.size(), explicit_vr, big, 0, false, false));
    return pos;
  }

 private:
  static constexpr uint32_t kUndefined = 0xffffffffu;
  struct Header {
    uint32_t length = 0;
    bool sequence = false;          // SQ (or undefined length in implicit VR)
    bool long_form = false;         // explicit VR with the 4-byte length
    bool implicit_content = false;  // UN of undefined length: its items are implicit VR little endian
  };

  static bool is_vr(char v0, char v1) {
    static const char* const kVrs[] = {"AE", "AS", "AT", "CS", "DA", "DS", "DT", "FL", "FD", "IS", "LO",
                                       "LT", "OB", "OD", "OF", "OL", "OV", "OW", "PN", "SH", "SL", "SQ",
                                       "SS", "ST", "SV", "TM", "UC", "UI", "UL", "UN", "UR", "US", "UT", "UV"};
    const char vr[2] = {v0, v1};
    return std::any_of(std::begin(kVrs), std::end(kVrs), [&](const char* k) { return k[0] == vr[0] && k[1] == vr[1]; });
  }
  std::span<const std::byte> b_;
  std::string name_;

  uint16_t u16(size_t at, bool big) const {
    uint16_t v;
    std::memcpy(&v, b_.data() + at, 2);
    return big ? __builtin_bswap16(v) : v;
  }
  uint32_t u32(size_t at, bool big) const {
    uint32_t v;
    std::memcpy(&v, b_.data() + at, 4);
    return big ? __builtin_bswap32(v) : v;
  }
  Error bad(const std::string& what) const {
    return input_error(fmt::format("{}: not a well-formed DICOM file ({})", name_, what));
  }

  // Reads the tag/VR/length header at pos, moves pos to the value, checks the length fits.
  Result<Header> element_header(size_t& pos, bool explicit_vr, bool big) const {
    if (b_.size() - pos < 8) return bad("truncated element header");
    Header h;
    if (!explicit_vr) {
      h.length = u32(pos + 4, big);
      pos += 8;
      h.sequence = h.length == kUndefined;
    } else {
      const char v0 = char(b_[pos + 4]), v1 = char(b_[pos + 5]);
      static const char* const kLong[] = {"OB", "OD", "OF", "OL", "OV", "OW", "SQ", "SV", "UC", "UN", "UR", "UT", "UV"};
      const std::string vr{v0, v1};
      if (!is_vr(v0, v1)) return bad("an unknown VR");
      if (std::find(std::begin(kLong), std::end(kLong), vr) != std::end(kLong)) {
        if (b_.size() - pos < 12) return bad("truncated element header");
        h.length = u32(pos + 8, big);
        h.long_form = true;
        pos += 12;
      } else {
        h.length = u16(pos + 6, big);
        pos += 8;
      }
      h.sequence = vr == "SQ" || (h.length == kUndefined && vr == "UN");
      // A UN element of undefined length holds a sequence encoded in implicit VR little endian
      // (PS3.5 6.2.2), whatever the data set's transfer syntax.
      h.implicit_content = h.length == kUndefined && vr == "UN";
      if (h.length == kUndefined && vr != "SQ" && vr != "UN" && vr != "OB" && vr != "OW")
        return bad("undefined length on a " + vr + " element");
    }
    if (h.length != kUndefined && h.length > b_.size() - pos) return bad("an element longer than the file");
    return h;
  }

  // Elements in [pos, end); with `until_delim`, stops after a sequence/item delimiter.
  // `fragments`: the items are encapsulated pixel data, skipped by length.
  Status walk(size_t& pos, size_t end, bool explicit_vr, bool big, int depth, bool until_delim, bool fragments) const {
    if (depth > 16) return bad("sequences nested deeper than 16");
    bool after_pixel_data = false;
    while (pos < end) {
      if (end - pos < 8) {
        if (depth == 0 && after_pixel_data) return Ok{};  // (a few bytes of padding)
        return bad("truncated element");
      }
      const uint16_t group = u16(pos, big), elem = u16(pos + 2, big);
      if (group == 0xfffe) {
        const uint32_t len = u32(pos + 4, big);
        pos += 8;
        if (elem == 0xe0dd || elem == 0xe00d) {
          if (until_delim) return Ok{};
          return bad("a delimiter outside a sequence");
        }
        if (elem != 0xe000) return bad("an unknown item tag");
        if (len == kUndefined) {
          if (fragments) return bad("a pixel data fragment of undefined length");
          IFO_TRY_STATUS(walk(pos, end, explicit_vr, big, depth + 1, true, false));
          continue;
        }
        if (len > end - pos) return bad("an item longer than its sequence");
        if (!fragments) {
          size_t inner = pos;
          IFO_TRY_STATUS(walk(inner, pos + len, explicit_vr, big, depth + 1, false, false));
        }
        pos += len;
        continue;
      }
      // After the top-level Pixel Data, writers leave padding: zero bytes, or others whose VR is no
      // VR; the data set ends there (in implicit VR, zeros read as empty elements). An element
      // there with a VR is read as one: the (FFFC,FFFC) Data Set Trailing Padding, and (refused, as
      // anywhere) one whose length GDCM would believe beyond the file's end.
      if (depth == 0 && after_pixel_data && explicit_vr && !is_vr(char(b_[pos + 4]), char(b_[pos + 5]))) return Ok{};
      IFO_TRY(h, element_header(pos, explicit_vr, big));
      const bool pixel = group == 0x7fe0 && elem == 0x0010;
      if (depth == 0 && pixel) after_pixel_data = true;
      if (h.length == kUndefined) {
        // A sequence of items, or encapsulated pixel data, up to its delimiter.
        const bool ex = h.implicit_content ? false : explicit_vr, be = h.implicit_content ? false : big;
        IFO_TRY_STATUS(walk(pos, end, ex, be, depth + 1, true, pixel));
        continue;
      }
      if (h.length > end - pos) return bad("an element longer than its parent");
      if (h.sequence) {
        size_t inner = pos;
        IFO_TRY_STATUS(walk(inner, pos + h.length, explicit_vr, big, depth + 1, false, false));
      }
      pos += h.length;
    }
    if (until_delim) return bad("a sequence without its delimiter");
    return Ok{};
  }
};

// Debian's GDCM is built with assertions: some inconsistent image attributes abort the process
// inside ImageReader (found by fuzzing: SamplesPerPixel > 4). So the data set is parsed first
// without interpreting the image, and the attributes the image reader trusts are checked here.
// (The element structure was walked already: read_series, before the decoder process starts.)
Status check_image_attributes(const DicomFile& f) {
  MemBuf buf(f.bytes);
  std::istream in(&buf);
  gdcm::Reader reader;
  reader.SetStream(in);
  if (!reader.Read()) return input_error(fmt::format("{}: GDCM cannot parse it as DICOM", f.name));
  const gdcm::DataSet& ds = reader.GetFile().GetDataSet();
  // GDCM's pixmap reader asserts that it knows the transfer syntax, and that a media storage class
  // it knows is an image (found by fuzzing: a Hanging Protocol SOP class with pixel attributes).
  const gdcm::FileMetaInformation& header = reader.GetFile().GetHeader();
  if (header.GetDataSetTransferSyntax() == gdcm::TransferSyntax::TS_END)
    return input_error(fmt::format("{}: GDCM cannot tell its transfer syntax", f.name));
  if (const gdcm::MediaStorage ms = header.GetMediaStorage();
      ms != gdcm::MediaStorage::MS_END && !gdcm::MediaStorage::IsImage(ms))
    return input_error(fmt::format("{}: its SOP class ({}) is not an image", f.name,
                                   gdcm::MediaStorage::GetMSString(ms) ? gdcm::MediaStorage::GetMSString(ms) : "?"));
  // An unsigned short attribute: absent (-1), or its value; a malformed one is an error. GDCM's
  // reader has already brought a big-endian data set's values into the machine's byte order
  // (swapping them again read Samples per Pixel 1 as 256 and refused every big-endian image).
  auto us = [&](uint16_t g, uint16_t e, const char* what) -> Result<int> {
    const gdcm::Tag tag(g, e);
    if (!ds.FindDataElement(tag)) return -1;
    const gdcm::ByteValue* bv = ds.GetDataElement(tag).GetByteValue();
    if (!bv || bv->GetLength() != 2 || !bv->GetPointer())
      return input_error(fmt::format("{}: {} is malformed", f.name, what));
    uint16_t v;
    std::memcpy(&v, bv->GetPointer(), 2);
    return int(v);
  };
  IFO_TRY(spp, us(0x0028, 0x0002, "SamplesPerPixel"));
  IFO_TRY(rows, us(0x0028, 0x0010, "Rows"));
  IFO_TRY(cols, us(0x0028, 0x0011, "Columns"));
  IFO_TRY(alloc, us(0x0028, 0x0100, "BitsAllocated"));
  IFO_TRY(stored, us(0x0028, 0x0101, "BitsStored"));
  IFO_TRY(high, us(0x0028, 0x0102, "HighBit"));
  IFO_TRY(repr, us(0x0028, 0x0103, "PixelRepresentation"));
  IFO_TRY(planar, us(0x0028, 0x0006, "PlanarConfiguration"));
  if (spp != -1 && spp != 1 && spp != 3)
    return input_error(fmt::format("{}: {} samples per pixel; Interfero reads grey-level and colour (3) images", f.name, spp));
  // PhotometricInterpretation: grey levels, or RGB and full-range YBR colour. A PALETTE COLOR image
  // without its lookup tables trips an assertion in GDCM's pixmap reader (found by fuzzing).
  std::string photometric;
  if (const gdcm::Tag pi_tag(0x0028, 0x0004); ds.FindDataElement(pi_tag)) {
    const gdcm::ByteValue* bv = ds.GetDataElement(pi_tag).GetByteValue();
    std::string pi = bv && bv->GetPointer() ? std::string(bv->GetPointer(), bv->GetLength()) : "";
    while (!pi.empty() && (pi.back() == ' ' || pi.back() == '\0')) pi.pop_back();
    photometric = pi;
    const bool colour = spp == 3;
    if (!colour && pi != "MONOCHROME1" && pi != "MONOCHROME2")
      return input_error(fmt::format("{}: PhotometricInterpretation '{}'; Interfero reads grey-level (MONOCHROME) and "
                                     "colour (RGB, YBR_FULL, YBR_FULL_422) images",
                                     f.name, pi));
    if (colour && pi != "RGB" && pi != "YBR_FULL" && pi != "YBR_FULL_422")
      return input_error(fmt::format("{}: a colour image in '{}'; Interfero reads RGB, YBR_FULL and YBR_FULL_422", f.name, pi));
  }
  if (rows == 0 || cols == 0 || rows == -1 || cols == -1)
    return input_error(fmt::format("{}: no image (Rows {} Columns {})", f.name, rows, cols));
  if (alloc != -1 && alloc != 1 && alloc != 8 && alloc != 16 && alloc != 32 && alloc != 64)
    return input_error(fmt::format("{}: BitsAllocated {} is not supported (1, 8, 16, 32, 64)", f.name, alloc));
  const int a = alloc == -1 ? 16 : alloc;
  if (stored != -1 && (stored < 1 || stored > a))
    return input_error(fmt::format("{}: BitsStored {} does not fit BitsAllocated {}", f.name, stored, a));
  if (high != -1 && (high >= a || (stored != -1 && high + 1 < stored)))
    return input_error(fmt::format("{}: HighBit {} does not fit BitsAllocated {} / BitsStored {}", f.name, high, a, stored));
  if (repr != -1 && repr != 0 && repr != 1)
    return input_error(fmt::format("{}: PixelRepresentation {} is neither 0 nor 1", f.name, repr));
  if (planar != -1 && planar != 0 && planar != 1)
    return input_error(fmt::format("{}: PlanarConfiguration {} is neither 0 nor 1", f.name, planar));
  // Native (uncompressed) pixel data must hold the whole image: GDCM's raw codec copies
  // Rows x Columns x frames x BitsAllocated/8 bytes without looking at the element's length (a heap
  // read overflow, found by fuzzing).
  const gdcm::Tag pixel_tag(0x7fe0, 0x0010);
  if (ds.FindDataElement(pixel_tag)) {
    const gdcm::DataElement& pd = ds.GetDataElement(pixel_tag);
    if (const gdcm::ByteValue* bv = pd.GetByteValue()) {
      long frames = 1;
      if (ds.FindDataElement(gdcm::Tag(0x0028, 0x0008))) {
        const gdcm::ByteValue* fv = ds.GetDataElement(gdcm::Tag(0x0028, 0x0008)).GetByteValue();
        if (fv && fv->GetPointer()) frames = std::strtol(std::string(fv->GetPointer(), fv->GetLength()).c_str(), nullptr, 10);
      }
      const uint64_t pixels = uint64_t(rows) * uint64_t(cols) * uint64_t(std::max(frames, 1L));
      // (1-bit pixels are packed, eight to a byte: segmentations)
      uint64_t need = a == 1 ? (pixels + 7) / 8 : pixels * uint64_t(a / 8) * uint64_t(spp == 3 ? 3 : 1);
      if (spp == 3 && photometric == "YBR_FULL_422") need = pixels * uint64_t(a / 8) * 2;  // chroma shared by pairs
      if (uint64_t(bv->GetLength()) < need)
        return input_error(fmt::format("{}: the pixel data holds {} bytes where {}x{}x{} {}-bit pixels need {}", f.name,
                                       uint64_t(bv->GetLength()), cols, rows, frames, a, need));
    }
  }
  // Rescale slope and intercept (DS): GDCM asserts a slope of 0, and takes 0 for a slope that is
  // missing beside an intercept (found by fuzzing).
  if (ds.FindDataElement(gdcm::Tag(0x0028, 0x1052)) != ds.FindDataElement(gdcm::Tag(0x0028, 0x1053)))
    return input_error(fmt::format("{}: RescaleIntercept and RescaleSlope must come together", f.name));
  for (const auto& [tag, what] : {std::pair{gdcm::Tag(0x0028, 0x1053), "RescaleSlope"},
                                  std::pair{gdcm::Tag(0x0028, 0x1052), "RescaleIntercept"}}) {
    if (!ds.FindDataElement(tag)) continue;
    const gdcm::ByteValue* bv = ds.GetDataElement(tag).GetByteValue();
    std::string text = bv && bv->GetPointer() ? std::string(bv->GetPointer(), bv->GetLength()) : "";
    const auto first = text.find_first_not_of(' ');
    text = first == std::string::npos ? "" : text.substr(first);
    char* end = nullptr;
    const double x = std::strtod(text.c_str(), &end);
    if (text.empty() || end == text.c_str() || !std::isfinite(x) || (tag.GetElement() == 0x1053 && x == 0.0))
      return input_error(fmt::format("{}: {} '{}' is not usable", f.name, what, text));
  }
  // The retired RecognitionCode: GDCM asserts it names ACR-NEMA when present.
  const gdcm::Tag recognition(0x0008, 0x0010);
  if (ds.FindDataElement(recognition)) {
    const gdcm::ByteValue* bv = ds.GetDataElement(recognition).GetByteValue();
    const std::string text = bv && bv->GetPointer() ? std::string(bv->GetPointer(), bv->GetLength()) : "";
    if (text.rfind("ACR-NEMA", 0) != 0 && text.rfind("ACRNEMA", 0) != 0 && text.rfind("MIPS 2.0", 0) != 0)
      return input_error(fmt::format("{}: RecognitionCode (0008,0010) '{}' is not ACR-NEMA", f.name, text));
  }
  const gdcm::Tag frames_tag(0x0028, 0x0008);
  if (ds.FindDataElement(frames_tag)) {
    const gdcm::ByteValue* bv = ds.GetDataElement(frames_tag).GetByteValue();
    const std::string text = bv && bv->GetPointer() ? std::string(bv->GetPointer(), bv->GetLength()) : "";
    char* end = nullptr;
    const long n = std::strtol(text.c_str(), &end, 10);
    if (text.empty() || n < 1 || n > 100000)
      return input_error(fmt::format("{}: NumberOfFrames '{}' is not a frame count", f.name, text));
  }
  return Ok{};
}

// A colour image as one sample a pixel: RGB (YBR_FULL converted first, PS3.3 C.7.6.3.1.2), interleaved
// or planar, reduced to its luminance (Rec. 709 weights, as float) with a warning, or to the channel
// asked for (0 R, 1 G, 2 B, in the stored type).
Status colour_to_one(const gdcm::Image& im, const DicomFile& f, uint64_t pixels, int channel, Slice& s) {
  if (s.sample != detail::Sample::U8 && s.sample != detail::Sample::U16)
    return input_error(fmt::format("{}: a colour image of {}-byte samples; Interfero reads 8- and 16-bit colour", f.name,
                                   detail::sample_bytes(s.sample)));
  if (channel > 2) return input_error(fmt::format("{}: --channel {} asked for, a colour image has 3 (R, G, B)", f.name, channel));
  const bool planar = im.GetPlanarConfiguration() == 1;
  const std::string pi = gdcm::PhotometricInterpretation::GetPIString(im.GetPhotometricInterpretation());
  const bool ybr = pi.rfind("YBR_FULL", 0) == 0;
  const bool wide = s.sample == detail::Sample::U16;
  const double full = wide ? 65535.0 : 255.0, half = wide ? 32768.0 : 128.0;
  auto at = [&](uint64_t i, int c) -> double {
    const uint64_t k = planar ? uint64_t(c) * pixels + i : i * 3 + uint64_t(c);
    if (wide) {
      uint16_t v;
      std::memcpy(&v, s.pixels.data() + k * 2, 2);
      return v;
    }
    return std::to_integer<uint8_t>(s.pixels[size_t(k)]);
  };
  std::vector<std::byte> out(static_cast<size_t>(pixels * (channel < 0 ? 4 : (wide ? 2 : 1))));
  for (uint64_t i = 0; i < pixels; ++i) {
    double rgb[3] = {at(i, 0), at(i, 1), at(i, 2)};
    if (ybr) {
      const double y = rgb[0], cb = rgb[1] - half, cr = rgb[2] - half;
      rgb[0] = std::clamp(y + 1.402 * cr, 0.0, full);
      rgb[1] = std::clamp(y - 0.344136 * cb - 0.714136 * cr, 0.0, full);
      rgb[2] = std::clamp(y + 1.772 * cb, 0.0, full);
    }
    if (channel < 0) {
      const float l = float(0.2126 * rgb[0] + 0.7152 * rgb[1] + 0.0722 * rgb[2]);
      std::memcpy(out.data() + i * 4, &l, 4);
    } else if (wide) {
      const uint16_t v = uint16_t(std::lround(rgb[channel]));
      std::memcpy(out.data() + i * 2, &v, 2);
    } else {
      out[size_t(i)] = std::byte(uint8_t(std::lround(rgb[channel])));
    }
  }
  s.pixels = std::move(out);
  if (channel < 0) s.sample = detail::Sample::F32;
  s.colour = channel < 0 ? 1 : 2;
  return Ok{};
}

// The pixels of a multi-bit image, as GDCM decodes them, and the rescale.
Status decode_pixels(const gdcm::Image& im, const DicomFile& f, uint64_t pixels, detail::Sample sample, Slice& s) {
  const uint64_t bytes = uint64_t(detail::sample_bytes(sample));
  // Uncompressed YBR_FULL_422: pairs of pixels share their chroma, Y1 Y2 Cb Cr (PS3.3 C.7.6.3.1.2):
  // expanded to three samples a pixel for colour_to_one.
  if (im.GetPhotometricInterpretation() == gdcm::PhotometricInterpretation::YBR_FULL_422 &&
      im.GetPixelFormat().GetSamplesPerPixel() == 3 && bytes == 1 && s.dims[0] % 2 == 0 &&
      im.GetBufferLength() == pixels * 2) {
    std::vector<std::byte> sub(static_cast<size_t>(pixels * 2));
    if (!im.GetBuffer(reinterpret_cast<char*>(sub.data())))
      return input_error(fmt::format("{}: the pixel data cannot be decoded", f.name));
    s.pixels.resize(static_cast<size_t>(pixels * 3));
    for (uint64_t i = 0; i < pixels; i += 2)
      for (uint64_t k = 0; k < 2; ++k) {
        s.pixels[size_t(3 * (i + k))] = sub[size_t(2 * i + k)];
        s.pixels[size_t(3 * (i + k) + 1)] = sub[size_t(2 * i + 2)];
        s.pixels[size_t(3 * (i + k) + 2)] = sub[size_t(2 * i + 3)];
      }
    s.rescale = {1.0, 0.0};
    return Ok{};
  }
  const uint64_t need = pixels * bytes * im.GetPixelFormat().GetSamplesPerPixel();
  // Compressed pixel data expands at most ~1000:1 (JPEG-LS/RLE of a constant image): a small file
  // claiming a huge image is corrupt.
  if (need > uint64_t(f.bytes.size()) * 1100 + (1u << 20) || im.GetBufferLength() != need)
    return input_error(fmt::format("{}: the header claims {}x{}x{} pixels, more than the file holds", f.name, s.dims[0],
                                   s.dims[1], s.dims[2]));
  s.pixels.resize(need);
  if (!im.GetBuffer(reinterpret_cast<char*>(s.pixels.data())))
    return input_error(fmt::format("{}: the pixel data cannot be decoded", f.name));
  s.rescale = {im.GetSlope(), im.GetIntercept()};
  if (!std::isfinite(s.rescale.slope) || !std::isfinite(s.rescale.intercept) || s.rescale.slope == 0)
    return input_error(fmt::format("{}: rescale slope {} / intercept {} are not usable", f.name, s.rescale.slope,
                                   s.rescale.intercept));
  return Ok{};
}

// Three numbers of a DS attribute ("x\\y\\z"), or nothing.
std::optional<std::array<double, 3>> ds_triple(const gdcm::DataSet& ds, const gdcm::Tag& tag) {
  if (!ds.FindDataElement(tag)) return std::nullopt;
  const gdcm::ByteValue* bv = ds.GetDataElement(tag).GetByteValue();
  if (!bv || !bv->GetPointer()) return std::nullopt;
  std::string text(bv->GetPointer(), bv->GetLength());
  std::replace(text.begin(), text.end(), '\\', ' ');
  std::istringstream in(text);
  std::array<double, 3> v{};
  for (double& x : v)
    if (!(in >> x) || !std::isfinite(x)) return std::nullopt;
  return v;
}

// The first item's data set of a sequence attribute, or null.
const gdcm::DataSet* first_item(const gdcm::DataSet& ds, const gdcm::Tag& tag) {
  if (!ds.FindDataElement(tag)) return nullptr;
  gdcm::SmartPointer<gdcm::SequenceOfItems> sq = ds.GetDataElement(tag).GetValueAsSQ();
  if (!sq || sq->GetNumberOfItems() < 1) return nullptr;
  return &sq->GetItem(1).GetNestedDataSet();
}

// An enhanced multi-frame image (CT, MR, ...) keeps each frame's position in its per-frame functional
// groups (5200,9230) > Plane Position (0020,9113) > ImagePositionPatient; the frames are stored in any
// order. Ordered along the slice normal `n` as a series is, the z spacing from their median gap and
// the origin from the first; without a position for every frame, the file's order stays.
Status order_frames(const gdcm::DataSet& ds, const DicomFile& f, const double n[3], Slice& s) {
  const gdcm::Tag per_frame(0x5200, 0x9230), plane_position(0x0020, 0x9113), ipp(0x0020, 0x0032);
  if (!ds.FindDataElement(per_frame)) return Ok{};
  gdcm::SmartPointer<gdcm::SequenceOfItems> sq = ds.GetDataElement(per_frame).GetValueAsSQ();
  const unsigned frames = s.dims[2];
  if (!sq || sq->GetNumberOfItems() != frames) return Ok{};
  struct Frame {
    double position;
    std::array<double, 3> ipp;
    unsigned index;
  };
  std::vector<Frame> order;
  for (unsigned k = 0; k < frames; ++k) {
    const gdcm::DataSet* pos = first_item(sq->GetItem(k + 1).GetNestedDataSet(), plane_position);
    const auto p = pos ? ds_triple(*pos, ipp) : std::nullopt;
    if (!p) return Ok{};
    order.push_back({n[0] * (*p)[0] + n[1] * (*p)[1] + n[2] * (*p)[2], *p, k});
  }
  std::stable_sort(order.begin(), order.end(), [](const Frame& a, const Frame& b) { return a.position < b.position; });
  std::vector<double> gaps;
  for (size_t k = 1; k < order.size(); ++k) {
    gaps.push_back(order[k].position - order[k - 1].position);
    if (!(gaps.back() > 1e-6))
      return input_error(fmt::format("{}: frames {} and {} lie at the same position ({} mm along the normal)", f.name,
                                     order[k - 1].index + 1, order[k].index + 1, order[k].position));
  }
  std::vector<double> sorted = gaps;
  std::nth_element(sorted.begin(), sorted.begin() + long(sorted.size() / 2), sorted.end());
  const double dz = sorted[sorted.size() / 2];
  const auto [lo, hi] = std::minmax_element(gaps.begin(), gaps.end());
  const size_t frame_bytes = s.pixels.size() / frames;
  std::vector<std::byte> reordered(s.pixels.size());
  for (size_t k = 0; k < order.size(); ++k)
    std::memcpy(reordered.data() + k * frame_bytes, s.pixels.data() + size_t(order[k].index) * frame_bytes, frame_bytes);
  s.pixels = std::move(reordered);
  s.spacing[2] = dz;
  for (int a = 0; a < 3; ++a) s.origin[a] = order.front().ipp[size_t(a)];
  s.position = order.front().position;
  s.frames_sorted = *hi - *lo > 0.01 * dz ? 2 : 1;
  return Ok{};
}

Result<Slice> read_slice(const DicomFile& f, int channel) {
  IFO_TRY_STATUS(check_image_attributes(f));
  MemBuf buf(f.bytes);
  std::istream in(&buf);
  gdcm::ImageReader reader;
  reader.SetStream(in);
  if (!reader.Read()) return input_error(fmt::format("{}: GDCM cannot read a DICOM image from it", f.name));
  const gdcm::Image& im = reader.GetImage();
  Slice s;
  s.name = f.name;
  const unsigned nd = im.GetNumberOfDimensions();
  const unsigned* d = im.GetDimensions();
  if (nd < 2 || nd > 3 || !d) return input_error(fmt::format("{}: a {}-dimensional image", f.name, nd));
  for (unsigned a = 0; a < nd; ++a) s.dims[a] = d[a];
  for (int a = 0; a < 3; ++a)
    if (s.dims[a] < 1 || s.dims[a] > 1000000)
      return input_error(fmt::format("{}: image size {}x{}x{} is not valid", f.name, s.dims[0], s.dims[1], s.dims[2]));
  IFO_TRY(sample, sample_for(im.GetPixelFormat(), f.name));
  s.sample = sample;
  const uint64_t pixels = uint64_t(s.dims[0]) * s.dims[1] * s.dims[2];
  if (im.GetPixelFormat().GetScalarType() == gdcm::PixelFormat::SINGLEBIT) {
    // A segmentation: eight pixels a byte, the first in the least significant bit (PS3.5 8.1.1);
    // read as 0/1 bytes.
    // (GDCM hands over the element's bytes, padded to an even length.)
    const uint64_t packed = (pixels + 7) / 8, given = im.GetBufferLength();
    if (given < packed || given > packed + 1 || given > uint64_t(f.bytes.size()))
      return input_error(fmt::format("{}: the header claims {}x{}x{} one-bit pixels, more than the file holds", f.name,
                                     s.dims[0], s.dims[1], s.dims[2]));
    ByteBuffer bits(static_cast<size_t>(given));
    if (!im.GetBuffer(reinterpret_cast<char*>(bits.data())))
      return input_error(fmt::format("{}: the pixel data cannot be decoded", f.name));
    s.pixels.resize(static_cast<size_t>(pixels));
    for (uint64_t i = 0; i < pixels; ++i)
      s.pixels[size_t(i)] = std::byte((std::to_integer<uint8_t>(bits[size_t(i / 8)]) >> (i % 8)) & 1u);
    s.rescale = {1.0, 0.0};
  } else {
    IFO_TRY_STATUS(decode_pixels(im, f, pixels, sample, s));
    if (im.GetPixelFormat().GetSamplesPerPixel() == 3) IFO_TRY_STATUS(colour_to_one(im, f, pixels, channel, s));
  }
  for (int a = 0; a < 3; ++a) {
    s.spacing[a] = im.GetSpacing(a);
    s.origin[a] = im.GetOrigin(a);
  }
  for (int i = 0; i < 6; ++i) s.cosines[i] = im.GetDirectionCosines(i);
  for (double x : s.spacing)
    if (!(x > 0) || !std::isfinite(x)) return input_error(fmt::format("{}: pixel spacing is not a positive length", f.name));
  for (double x : s.origin)
    if (!std::isfinite(x)) return input_error(fmt::format("{}: ImagePositionPatient is not finite", f.name));
  const double* r = s.cosines;
  const double n[3] = {r[1] * r[5] - r[2] * r[4], r[2] * r[3] - r[0] * r[5], r[0] * r[4] - r[1] * r[3]};
  s.position = n[0] * s.origin[0] + n[1] * s.origin[1] + n[2] * s.origin[2];
  if (!std::isfinite(s.position)) return input_error(fmt::format("{}: ImageOrientationPatient is not usable", f.name));
  if (s.dims[2] > 1) IFO_TRY_STATUS(order_frames(reader.GetFile().GetDataSet(), f, n, s));
  return s;
}

}  // namespace

namespace {
Result<scene::Volume> read_series(const std::vector<DicomFile>& files, const std::string& name, int channel);
}  // namespace

bool looks_like_dicom(std::span<const std::byte> b) {
  return b.size() >= 132 && std::memcmp(b.data() + 128, "DICM", 4) == 0;
}

bool looks_like_dicom_without_preamble(std::span<const std::byte> b) {
  // The file meta group's first element at offset 0: (0002,0000) or (0002,0001), little endian,
  // with an explicit VR of group 0002's (UL, OB) or an implicit 4- or 2-byte length.
  if (b.size() < 12) return false;
  auto at = [&](size_t i) { return std::to_integer<uint8_t>(b[i]); };
  if (at(0) != 0x02 || at(1) != 0 || at(3) != 0 || at(2) > 0x01) return false;
  const char v0 = char(at(4)), v1 = char(at(5));
  if ((v0 == 'U' && v1 == 'L') || (v0 == 'O' && v1 == 'B')) return true;
  const uint32_t len = uint32_t(at(4)) | uint32_t(at(5)) << 8 | uint32_t(at(6)) << 16 | uint32_t(at(7)) << 24;
  return len == (at(2) == 0 ? 4u : 2u);
}

bool looks_like_dicom_dataset(std::span<const std::byte> b) {
  // A data set from byte 0 in implicit VR little endian (old archives wrote no preamble and no file
  // meta group): ascending tags from group 0008 whose lengths fit the file, for its first elements.
  // An explicit VR element read this way has its VR's letters in its length, which never fits.
  auto u16 = [&](size_t i) { return uint32_t(std::to_integer<uint8_t>(b[i])) | uint32_t(std::to_integer<uint8_t>(b[i + 1])) << 8; };
  size_t pos = 0;
  uint32_t last = 0;
  int n = 0;
  while (pos + 8 <= b.size() && n < 6) {
    const uint32_t group = u16(pos), tag = group << 16 | u16(pos + 2), len = u16(pos + 4) | u16(pos + 6) << 16;
    if (n == 0 && group != 0x0008) return false;
    if (tag <= last) return false;
    if (group == 0x7fe0 || len == 0xffffffffu) return n >= 2;  // the pixel data, or a sequence: enough seen
    if (len > b.size() - pos - 8) return false;
    last = tag;
    pos += 8 + size_t(len);
    ++n;
  }
  return n >= 3;
}

Result<scene::Volume> read_dicom_series(const std::vector<DicomFile>& files, const std::string& name, int channel) {
  // GDCM reports some damage by throwing (std::bad_alloc among them, for a length it believed).
  try {
    return read_series(files, name, channel);
  } catch (const std::exception& e) {
    return input_error(fmt::format("{}: GDCM failed on the file: {}", name, e.what()));
  }
}

namespace {

// GDCM decodes in a child process. Debian builds it with its assertions on, and damaged files keep
// reaching assertions and allocations no check of ours foresaw (fuzzing found a new one every few
// minutes after ten were fixed by checks): in a child, an abort costs one error line naming the
// file, never the process. One child per series; the slices come back through a pipe.
bool write_all(int fd, const void* p, size_t n) {
  const char* c = static_cast<const char*>(p);
  while (n > 0) {
    const ssize_t w = ::write(fd, c, n);
    if (w < 0 && errno == EINTR) continue;
    if (w <= 0) return false;
    c += w;
    n -= size_t(w);
  }
  return true;
}
bool read_exact(int fd, void* p, size_t n) {
  char* c = static_cast<char*>(p);
  while (n > 0) {
    const ssize_t r = ::read(fd, c, n);
    if (r < 0 && errno == EINTR) continue;
    if (r <= 0) return false;
    c += r;
    n -= size_t(r);
  }
  return true;
}

// A slice's fixed fields, as they cross the pipe.
struct SliceRecord {
  uint32_t dims[3];
  int32_t sample;
  int32_t colour;  // Slice::colour
  int32_t frames_sorted;  // Slice::frames_sorted
  double slope, intercept, spacing[3], origin[3], cosines[6], position;
  uint64_t pixel_bytes;
};

[[noreturn]] void decode_in_child(int fd, const std::vector<DicomFile>& files, int channel) {
  for (const auto& f : files) {
    Result<Slice> r = input_error("");
    try {
      r = read_slice(f, channel);
    } catch (const std::exception& e) {
      r = input_error(fmt::format("{}: GDCM failed on the file: {}", f.name, e.what()));
    }
    const uint8_t ok = r.ok() ? 1 : 0;
    if (!write_all(fd, &ok, 1)) _exit(3);
    if (!r.ok()) {
      const std::string& m = r.error().message;
      const uint64_t n = m.size();
      write_all(fd, &n, 8);
      write_all(fd, m.data(), m.size());
      _exit(0);
    }
    const Slice& sl = r.value();
    SliceRecord rec{};
    for (int a = 0; a < 3; ++a) {
      rec.dims[a] = sl.dims[a];
      rec.spacing[a] = sl.spacing[a];
      rec.origin[a] = sl.origin[a];
    }
    rec.sample = int32_t(sl.sample);
    rec.colour = sl.colour;
    rec.frames_sorted = sl.frames_sorted;
    rec.slope = sl.rescale.slope;
    rec.intercept = sl.rescale.intercept;
    for (int i = 0; i < 6; ++i) rec.cosines[i] = sl.cosines[i];
    rec.position = sl.position;
    rec.pixel_bytes = sl.pixels.size();
    if (!write_all(fd, &rec, sizeof rec) || !write_all(fd, sl.pixels.data(), sl.pixels.size())) _exit(3);
  }
  _exit(0);
}

Result<std::vector<Slice>> read_slices_isolated(const std::vector<DicomFile>& files, const std::string& name, int channel) {
  int fds[2];
  if (::pipe(fds) != 0) return internal_error(fmt::format("{}: cannot make a pipe for the DICOM decoder", name));
  const pid_t pid = ::fork();
  if (pid < 0) {
    ::close(fds[0]);
    ::close(fds[1]);
    return internal_error(fmt::format("{}: cannot start the DICOM decoder process", name));
  }
  if (pid == 0) {
    ::close(fds[0]);
    // The child dies of its own faults: the host's handlers (a test framework's, which would report
    // a failure from here) are not run in it.
    for (int sig : {SIGPIPE, SIGABRT, SIGSEGV, SIGBUS, SIGFPE, SIGILL}) std::signal(sig, SIG_DFL);
    // GDCM's assertion text would be a second line beside the one error this reports.
    if (const int null = ::open("/dev/null", O_WRONLY); null >= 0) {
      ::dup2(null, 1);
      ::dup2(null, 2);
    }
    decode_in_child(fds[1], files, channel);
  }
  ::close(fds[1]);
  std::vector<Slice> slices;
  std::optional<Error> failure;
  while (slices.size() < files.size()) {
    uint8_t ok = 0;
    if (!read_exact(fds[0], &ok, 1)) break;
    if (!ok) {
      uint64_t n = 0;
      std::string m;
      if (read_exact(fds[0], &n, 8) && n < (1u << 20)) {
        m.resize(n);
        if (!read_exact(fds[0], m.data(), n)) m.clear();
      }
      failure = input_error(m.empty() ? fmt::format("{}: the DICOM decoder failed", files[slices.size()].name) : m);
      break;
    }
    SliceRecord rec{};
    if (!read_exact(fds[0], &rec, sizeof rec)) break;
    Slice sl;
    sl.name = files[slices.size()].name;
    for (int a = 0; a < 3; ++a) {
      sl.dims[a] = rec.dims[a];
      sl.spacing[a] = rec.spacing[a];
      sl.origin[a] = rec.origin[a];
    }
    sl.sample = detail::Sample(rec.sample);
    sl.colour = rec.colour;
    sl.frames_sorted = rec.frames_sorted;
    sl.rescale = {rec.slope, rec.intercept};
    for (int i = 0; i < 6; ++i) sl.cosines[i] = rec.cosines[i];
    sl.position = rec.position;
    sl.pixels.resize(rec.pixel_bytes);  // (bounded by the child's own checks of the file's size)
    if (!read_exact(fds[0], sl.pixels.data(), sl.pixels.size())) break;
    slices.push_back(std::move(sl));
  }
  ::close(fds[0]);
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  if (failure) return *failure;
  if (slices.size() < files.size()) {
    const std::string& which = files[slices.size()].name;
    if (WIFSIGNALED(status))
      return input_error(fmt::format("{}: GDCM aborted while decoding it (signal {}): the file is damaged", which,
                                     WTERMSIG(status)));
    return input_error(fmt::format("{}: the DICOM decoder stopped (exit code {})", which,
                                   WIFEXITED(status) ? WEXITSTATUS(status) : -1));
  }
  return slices;
}

// Deflated explicit VR little endian (1.2.840.10008.1.2.1.99) is the data set through raw deflate
// after a plain file meta group. Returns the file in explicit VR little endian (the meta group
// rewritten to say so, the data set inflated, bounded: deflate expands at most ~1032:1), or nothing
// when the file is not deflated. `f` must have its preamble.
Result<std::optional<std::vector<std::byte>>> inflate_deflated(std::span<const std::byte> b, const std::string& name) {
  auto u16 = [&](size_t i) { return uint32_t(std::to_integer<uint8_t>(b[i])) | uint32_t(std::to_integer<uint8_t>(b[i + 1])) << 8; };
  size_t pos = 132;
  std::vector<std::byte> meta;
  bool deflated = false;
  auto put = [&](const void* p, size_t n) {
    const auto* c = static_cast<const std::byte*>(p);
    meta.insert(meta.end(), c, c + n);
  };
  while (pos + 8 <= b.size() && u16(pos) == 0x0002) {
    const uint32_t elem = u16(pos + 2);
    const char v0 = char(b[pos + 4]), v1 = char(b[pos + 5]);
    const bool long_form = (v0 == 'O' && v1 == 'B') || (v0 == 'U' && v1 == 'N') || (v0 == 'O' && v1 == 'W');
    const size_t head = long_form ? 12 : 8;
    if (pos + head > b.size()) return std::optional<std::vector<std::byte>>{};
    const uint32_t len = long_form ? (u16(pos + 8) | u16(pos + 10) << 16) : u16(pos + 6);
    if (len > b.size() - pos - head) return std::optional<std::vector<std::byte>>{};  // the walk reports it
    if (elem == 0x0010) {
      std::string ts(reinterpret_cast<const char*>(b.data() + pos + head), len);
      while (!ts.empty() && (ts.back() == '\0' || ts.back() == ' ')) ts.pop_back();
      deflated = ts == "1.2.840.10008.1.2.1.99";
    }
    if (elem != 0x0000 && elem != 0x0010) put(b.data() + pos, head + len);
    pos += head + len;
  }
  if (!deflated) return std::optional<std::vector<std::byte>>{};
  // The meta group again, naming explicit VR little endian, with its length.
  static const uint8_t kTs[] = {2, 0, 0x10, 0, 'U', 'I', 20, 0, '1', '.', '2', '.', '8', '4', '0', '.', '1', '0',
                                '0', '0', '8', '.', '1', '.', '2', '.', '1', 0};
  put(kTs, sizeof kTs);
  const uint32_t group = uint32_t(meta.size());
  const uint8_t gl[12] = {2, 0, 0, 0, 'U', 'L', 4, 0, uint8_t(group), uint8_t(group >> 8), uint8_t(group >> 16), uint8_t(group >> 24)};
  std::vector<std::byte> out(b.begin(), b.begin() + 132);
  out.insert(out.end(), reinterpret_cast<const std::byte*>(gl), reinterpret_cast<const std::byte*>(gl) + 12);
  out.insert(out.end(), meta.begin(), meta.end());
  const size_t start = out.size();
  IFO_TRY(data, inflate_bounded(b.subspan(pos), uint64_t(b.size() - pos) * 1100 + (1u << 20), name, true));
  out.insert(out.end(), data.begin(), data.end());
  spdlog::debug("{}: deflated data set, {} bytes inflated to {}", name, b.size() - pos, out.size() - start);
  return std::optional<std::vector<std::byte>>{std::move(out)};
}

Result<scene::Volume> read_series(const std::vector<DicomFile>& files, const std::string& name, int channel) {
  if (files.empty()) return input_error(fmt::format("{}: no DICOM files", name));
  gdcm::Trace::SetWarning(false);
  gdcm::Trace::SetError(false);
  gdcm::Trace::SetDebug(false);
  // A file without the 128-byte preamble and "DICM" (old writers) gets them, so that our walk and
  // GDCM see the layout the standard gives.
  std::vector<std::vector<std::byte>> prefixed;
  std::vector<DicomFile> standard = files;
  for (auto& f : standard) {
    if (looks_like_dicom(f.bytes)) continue;
    // A data set with no file meta group at all gets one naming implicit VR little endian, the
    // only transfer syntax such files were written in: (0002,0000), (0002,0001), (0002,0010).
    static const uint8_t kImplicitMeta[] = {2, 0, 0, 0, 'U', 'L', 4, 0, 40, 0, 0, 0,                      // group length 40
                                            2, 0, 1, 0, 'O', 'B', 0, 0, 2, 0, 0, 0, 0, 1,                // version
                                            2, 0, 0x10, 0, 'U', 'I', 18, 0, '1', '.', '2', '.', '8', '4', '0', '.', '1',
                                            '0', '0', '0', '8', '.', '1', '.', '2', 0};                  // transfer syntax
    size_t meta = 0;
    if (looks_like_dicom_without_preamble(f.bytes)) {
      spdlog::warn("{}: a DICOM file without its 128-byte preamble and DICM marker", f.name);
    } else if (looks_like_dicom_dataset(f.bytes)) {
      spdlog::warn("{}: a DICOM data set without File Meta Information (an old archive's): read as implicit VR little "
                   "endian",
                   f.name);
      meta = sizeof kImplicitMeta;
    } else {
      return input_error(fmt::format("{}: not a DICOM file (no DICM marker, no file meta information)", f.name));
    }
    auto& p = prefixed.emplace_back(132 + meta + f.bytes.size());
    std::memcpy(p.data() + 128, "DICM", 4);
    std::memcpy(p.data() + 132, kImplicitMeta, meta);
    std::memcpy(p.data() + 132 + meta, f.bytes.data(), f.bytes.size());
    f.bytes = p;
  }
  // A deflated data set is inflated first: our walk and GDCM then see explicit VR little endian.
  for (auto& f : standard) {
    IFO_TRY(inflated, inflate_deflated(f.bytes, f.name));
    if (!inflated) continue;
    f.bytes = prefixed.emplace_back(std::move(*inflated));
  }
  // Our own checks run here, in this process (the fuzzer sees them); GDCM only in the child, on the
  // data set without what follows it.
  for (auto& f : standard) {
    IFO_TRY(end, ElementWalker(f.bytes, f.name).walk_file());
    if (end < f.bytes.size())
      spdlog::debug("{}: {} bytes after the data set (padding) are not read", f.name, f.bytes.size() - end);
    f.bytes = f.bytes.first(end);
  }
  IFO_TRY(decoded, read_slices_isolated(standard, name, channel));
  if (!decoded.empty() && decoded.front().frames_sorted)
    spdlog::info("{}: {} frames ordered by their per-frame positions, {} mm apart{}", name, decoded.front().dims[2],
                 decoded.front().spacing[2],
                 decoded.front().frames_sorted == 2 ? " (the median: the gaps vary; missing frames?)" : "");
  if (!decoded.empty() && decoded.front().colour == 1)
    spdlog::warn("{}: a colour image, read as its luminance (Rec. 709 weights); --channel R, G or B reads one channel", name);
  else if (!decoded.empty() && decoded.front().colour == 2)
    spdlog::info("{}: a colour image, channel {} read", name, "RGB"[std::clamp(channel, 0, 2)]);
  std::vector<Slice> slices;
  for (auto& s : decoded) {
    if (!slices.empty()) {
      const Slice& a = slices.front();
      if (s.dims[0] != a.dims[0] || s.dims[1] != a.dims[1] || s.sample != a.sample)
        return input_error(fmt::format("{}: {}x{} pixels of another type than {} ({}x{})", s.name, s.dims[0], s.dims[1],
                                       a.name, a.dims[0], a.dims[1]));
      if (s.dims[2] != 1 || a.dims[2] != 1)
        return input_error(fmt::format("{}: a multi-frame file in a series of several files", name));
    }
    slices.push_back(std::move(s));
  }
  std::stable_sort(slices.begin(), slices.end(), [](const Slice& a, const Slice& b) { return a.position < b.position; });
  double dz = slices.front().spacing[2];
  if (slices.size() > 1) {
    std::vector<double> gaps;
    for (size_t i = 1; i < slices.size(); ++i) gaps.push_back(slices[i].position - slices[i - 1].position);
    for (size_t i = 0; i < gaps.size(); ++i)
      if (!(gaps[i] > 1e-6))
        return input_error(fmt::format("{}: {} and {} lie at the same position ({} mm along the normal)", name,
                                       slices[i].name, slices[i + 1].name, slices[i].position));
    std::vector<double> sorted = gaps;
    std::nth_element(sorted.begin(), sorted.begin() + sorted.size() / 2, sorted.end());
    dz = sorted[sorted.size() / 2];
    const auto [lo, hi] = std::minmax_element(gaps.begin(), gaps.end());
    if (*hi - *lo > 0.01 * dz)
      spdlog::warn("{}: slice gaps vary from {} to {} mm; rendering with the median {} mm (missing slices?)", name, *lo,
                   *hi, dz);
  }
  const Slice& first = slices.front();
  bool rescaled = false;
  for (const auto& s : slices) rescaled |= !s.rescale.identity();
  scene::Volume v;
  v.dims = {int64_t(first.dims[0]), int64_t(first.dims[1]), int64_t(first.dims[2] * slices.size())};
  v.spacing = {first.spacing[0], first.spacing[1], dz};
  v.unit = "mm";
  for (int a = 0; a < 3; ++a) v.origin[a] = first.origin[a];
  // One type for the whole series: float32 as soon as any slice is rescaled.
  v.type = rescaled ? scene::VoxelType::F32 : detail::voxel_type_for(first.sample, {});
  v.data.resize(v.voxel_count() * scene::voxel_type_size(v.type));
  const uint64_t per_file = uint64_t(first.dims[0]) * first.dims[1] * first.dims[2];
  for (size_t k = 0; k < slices.size(); ++k) {
    // (decode_samples converts whenever the volume is float32, so unscaled slices of a rescaled series too)
    detail::decode_samples(v, k * per_file, slices[k].pixels.data(), per_file, slices[k].sample, false,
                           slices[k].rescale);
  }
  return v;
}

}  // namespace

}  // namespace interfero::io
