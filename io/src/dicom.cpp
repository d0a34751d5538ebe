#include <interfero/io/dicom.hpp>
#include "builtin_readers.hpp"
#include <interfero/io/volume_io.hpp>

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <optional>

#include "dicom_codec.hpp"
#include "dicom_dataset.hpp"
#include "dicom_image.hpp"
#include "samples.hpp"

// A series: each file's structure walked (dicom_dataset.cpp), its image attributes read
// (dicom_image.cpp), its pixels decoded there when native and by GDCM in a child process when
// compressed (dicom_codec.cpp); then the slices sorted along their normal into one volume.

namespace interfero::io {

using dicom::Slice;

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
  return read_series(files, name, channel);
}

namespace {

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
  // Everything but a compressed syntax's decoding runs here, in this process (the fuzzer sees it);
  // GDCM only in the child, on the data set without what follows it.
  std::vector<dicom::DataSet> sets;
  std::vector<dicom::ImageHeader> headers;
  sets.reserve(standard.size());  // (the headers point into the data sets' elements)
  headers.reserve(standard.size());
  for (auto& f : standard) {
    IFO_TRY(ds, dicom::walk_file(f.bytes, f.name));
    if (ds.end < f.bytes.size())
      spdlog::debug("{}: {} bytes after the data set (padding) are not read", f.name, f.bytes.size() - ds.end);
    f.bytes = f.bytes.first(ds.end);
    const dicom::DataSet& set = sets.emplace_back(std::move(ds));
    IFO_TRY(h, dicom::read_header(set, f.bytes, f.name));
    headers.push_back(std::move(h));
  }
  std::vector<dicom::CodecJob> jobs;
  for (size_t k = 0; k < standard.size(); ++k)
    if (sets[k].encapsulated_syntax) jobs.push_back({standard[k].name, standard[k].bytes, &headers[k]});
  IFO_TRY(codec, dicom::decode_compressed(jobs, name));
  std::vector<Slice> decoded;
  for (size_t k = 0, next = 0; k < standard.size(); ++k) {
    const dicom::ImageHeader& h = headers[k];
    const DicomFile& f = standard[k];
    if (sets[k].encapsulated_syntax) {
      const dicom::Decoded& d = codec[next++];
      IFO_TRY(s, dicom::make_slice(h, d.pixels, false, d.photometric, d.planar, true, channel, f.name));
      decoded.push_back(std::move(s));
    } else {
      const auto value = f.bytes.subspan(h.pixels->offset, size_t(h.pixels->length));
      IFO_TRY(s, dicom::make_slice(h, value, sets[k].big_endian, h.photometric, h.planar, false, channel, f.name));
      decoded.push_back(std::move(s));
    }
  }
  if (!headers.empty() && headers.front().dose_offsets)
    spdlog::info("{}: {} dose frames placed by their GridFrameOffsetVector", name, headers.front().frames);
  if (!decoded.empty() && decoded.front().frames_sorted)
    spdlog::info("{}: {} frames ordered by their positions, {} mm apart{}", name, decoded.front().dims[2],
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

Reader dicom_reader() {
  return {"DICOM", "DICOM",
          kChannel,
          [](const Source& s) {
            const auto h = s.head();
            if (looks_like_dicom(h)) return Match::strong;
            // The weakest signatures (a file meta group, or a data set, at offset 0): after every
            // format that names itself.
            return looks_like_dicom_without_preamble(h) || looks_like_dicom_dataset(h) ? Match::weak : Match::none;
          },
          [](Source& s) -> Result<scene::Volume> {
            IFO_TRY(bytes, s.content());
            return read_dicom_series({DicomFile{s.name(), bytes}}, s.name(), s.options().channel);
          }};
}

}  // namespace interfero::io
