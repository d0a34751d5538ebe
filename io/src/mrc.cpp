#include <interfero/io/mrc.hpp>
#include "builtin_readers.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <memory>
#include <vector>

#include <spdlog/spdlog.h>

namespace interfero::io {

namespace {

// std::byteswap is C++23.
uint16_t bswap(uint16_t v) { return __builtin_bswap16(v); }
uint32_t bswap(uint32_t v) { return __builtin_bswap32(v); }

struct HeaderReader {
  std::span<const std::byte> b;
  bool swap = false;
  uint32_t u32(size_t word) const {  // 1-based word index, as the format's documentation counts
    uint32_t v;
    std::memcpy(&v, b.data() + 4 * (word - 1), 4);
    return swap ? bswap(v) : v;
  }
  int32_t i32(size_t word) const { return int32_t(u32(word)); }
  float f32(size_t word) const { return std::bit_cast<float>(u32(word)); }
};

double half_to_double(uint16_t h) {
  const int s = h >> 15, e = (h >> 10) & 0x1f, m = h & 0x3ff;
  double v;
  if (e == 0) v = std::ldexp(double(m), -24);
  else if (e == 31) v = m ? std::nan("") : INFINITY;
  else v = std::ldexp(double(m | 0x400), e - 25);
  return s ? -v : v;
}

}  // namespace

bool looks_like_mrc(std::span<const std::byte> bytes) {
  // (a file cut inside its header is an MRC file too, so that the reader says it is truncated:
  // "MAP" at 208 is all the sniff reads)
  return bytes.size() >= 211 && std::memcmp(bytes.data() + 208, "MAP", 3) == 0;
}

namespace {
Result<scene::Volume> decode_mrc(std::span<const std::byte> bytes, const std::string& name, MrcInfo* info_out,
                                 const std::shared_ptr<const MappedFile>& mapping, const MrcCache* cache,
                                 uint64_t gather_bytes) {
  if (bytes.size() < 1024)
    return input_error(fmt::format("{}: truncated: {} bytes, shorter than the 1024-byte MRC header", name, bytes.size()));
  HeaderReader r{bytes};
  // MACHST: 0x44 0x44 (or 0x44 0x41) little endian, 0x11 0x11 big endian. Files without it are
  // judged by whether MODE and the dimensions make sense either way.
  const auto m0 = std::to_integer<uint8_t>(bytes[212]);
  bool big = m0 == 0x11;
  if (m0 != 0x44 && m0 != 0x11) {
    const uint32_t mode_le = r.u32(4);
    big = mode_le > 16;
  }
  r.swap = big != (std::endian::native == std::endian::big);
  MrcInfo info;
  info.big_endian = big;
  const int64_t n[3] = {r.i32(1), r.i32(2), r.i32(3)};
  info.mode = r.i32(4);
  info.start = {r.i32(5), r.i32(6), r.i32(7)};
  const int64_t grid[3] = {r.i32(8), r.i32(9), r.i32(10)};
  const double cell[3] = {r.f32(11), r.f32(12), r.f32(13)};
  info.axis_order = {r.i32(17), r.i32(18), r.i32(19)};
  info.stats = {r.f32(20), r.f32(21), r.f32(22), r.f32(55)};
  info.extended_header_bytes = r.i32(24);
  info.exttyp = std::string(reinterpret_cast<const char*>(bytes.data()) + 104, 4);
  for (int a = 0; a < 3; ++a)
    if (n[a] < 1 || n[a] > 1000000)
      return input_error(fmt::format("{}: dimension {} along axis {} is not a valid voxel count", name, n[a], a + 1));
  int voxel_bytes = 0;
  switch (info.mode) {
    case 0: voxel_bytes = 1; break;
    case 1: voxel_bytes = 2; break;
    case 2: voxel_bytes = 4; break;
    case 6: voxel_bytes = 2; break;
    case 12: voxel_bytes = 2; break;
    case 3: case 4: return input_error(fmt::format("{}: MRC mode {} (complex data) is not a density map", name, info.mode));
    default: return input_error(fmt::format("{}: MRC mode {} is not supported (0, 1, 2, 6, 12)", name, info.mode));
  }
  // MAPC/MAPR/MAPS must be a permutation of 1, 2, 3 (0 0 0 in old files means the standard order).
  auto order = info.axis_order;
  if (order == std::array<int, 3>{0, 0, 0}) order = {1, 2, 3};
  {
    bool seen[4] = {};
    for (int a : order) {
      if (a < 1 || a > 3 || seen[a])
        return input_error(fmt::format("{}: MAPC/MAPR/MAPS = {} {} {} is not an axis order", name, order[0], order[1],
                                       order[2]));
      seen[a] = true;
    }
  }
  info.axis_order = order;
  if (info.extended_header_bytes < 0 || uint64_t(info.extended_header_bytes) > bytes.size() - 1024)
    return input_error(fmt::format("{}: the extended header (NSYMBT = {}) runs past the end of the file", name,
                                   info.extended_header_bytes));
  const uint64_t count = uint64_t(n[0]) * uint64_t(n[1]) * uint64_t(n[2]);
  const uint64_t offset = 1024 + uint64_t(info.extended_header_bytes);
  const uint64_t need = count * uint64_t(voxel_bytes);
  // File axis k (0 = columns, 1 = rows, 2 = sections) is volume axis order[k] - 1.
  if (bytes.size() - offset < need) {
    // (the dimensions as `info` gives them, x y z; the file's own order beside them when it differs)
    int64_t d[3];
    for (int k = 0; k < 3; ++k) d[order[k] - 1] = n[k];
    const bool permuted = order != std::array<int, 3>{1, 2, 3};
    return input_error(fmt::format("{}: truncated: {} data bytes where {} x {} x {} voxels{} of mode {} need {}", name,
                                   bytes.size() - offset, d[0], d[1], d[2],
                                   permuted ? fmt::format(" (x y z; the file's columns, rows, sections: {} x {} x {})",
                                                          n[0], n[1], n[2])
                                            : std::string(),
                                   info.mode, need));
  }
  scene::Volume v;
  for (int k = 0; k < 3; ++k) v.dims[order[k] - 1] = n[k];
  // Spacing: the cell edge over the grid sampling, along each volume axis (angstrom). CELLA 0 0 0
  // is a cell left unset (no length at all: voxel units, a note); an axis without a length among
  // axes with one is a broken header, warned of, and takes the spacing of the first axis with one
  // (as a one-slice NRRD or a TIFF without slice spacing does) rather than an arbitrary 1 angstrom.
  bool has_length[3];
  for (int a = 0; a < 3; ++a) has_length[a] = grid[a] > 0 && cell[a] > 0 && std::isfinite(cell[a]);
  const int first = has_length[0] ? 0 : has_length[1] ? 1 : has_length[2] ? 2 : -1;
  for (int a = 0; a < 3; ++a)
    v.spacing[a] = has_length[a] ? cell[a] / double(grid[a]) : first >= 0 ? cell[first] / double(grid[first]) : 1.0;
  v.unit = first >= 0 ? "angstrom" : "voxel";
  if (first < 0 && cell[0] == 0 && cell[1] == 0 && cell[2] == 0) {
    info.notes.push_back("CELLA is 0 0 0 (unset): spacing 1 voxel");
  } else if (first < 0 || !has_length[0] || !has_length[1] || !has_length[2]) {
    std::string without;
    for (int a = 0; a < 3; ++a)
      if (!has_length[a]) without += std::string(without.empty() ? "" : ", ") + "xyz"[a];
    const std::string taken = first >= 0 ? fmt::format("the {} axis's {:.6g} angstrom", "xyz"[first], v.spacing[first])
                                         : std::string("1 voxel");
    spdlog::warn("{}: CELLA {:g} {:g} {:g} over MX MY MZ {} {} {} gives no length along {}; spacing there taken as {}",
                 name, cell[0], cell[1], cell[2], grid[0], grid[1], grid[2], without, taken);
  }
  // NXSTART.. count along the file's columns, rows and sections.
  for (int k = 0; k < 3; ++k) v.origin[order[k] - 1] = double(info.start[k]) * v.spacing[order[k] - 1];
  const bool as_u16 = info.mode == 6;
  v.type = as_u16 ? scene::VoxelType::U16 : scene::VoxelType::F32;
  const std::byte* src = bytes.data() + offset;
  // Stored as the engine keeps it (float32 or uint16, native order, x fastest): one copy, or none
  // from a mapped file.
  const bool as_stored = order == std::array<int, 3>{1, 2, 3} && !r.swap && (info.mode == 2 || info.mode == 6);
  // One voxel, as the engine keeps it: uint16 for mode 6, float32 otherwise.
  auto decode_voxel = [&](const std::byte* p, std::byte* out) {
    if (as_u16) {
      uint16_t x;
      std::memcpy(&x, p, 2);
      if (r.swap) x = bswap(x);
      std::memcpy(out, &x, 2);
      return;
    }
    double val = 0;
    switch (info.mode) {
      case 0: val = double(std::bit_cast<int8_t>(std::to_integer<uint8_t>(*p))); break;
      case 1: {
        uint16_t x;
        std::memcpy(&x, p, 2);
        val = double(std::bit_cast<int16_t>(r.swap ? bswap(x) : x));
        break;
      }
      case 2: {
        uint32_t x;
        std::memcpy(&x, p, 4);
        val = std::bit_cast<float>(r.swap ? bswap(x) : x);
        break;
      }
      case 12: {
        uint16_t x;
        std::memcpy(&x, p, 2);
        val = half_to_double(r.swap ? bswap(x) : x);
        break;
      }
    }
    const float f = float(val);
    std::memcpy(out, &f, 4);
  };
  const size_t out_bytes = as_u16 ? 2 : 4;
  // (at a multiple of the voxel's size: an extended header of odd length leaves the voxels misaligned,
  // and a misaligned float is undefined behaviour to load)
  if (as_stored && mapping && offset % uint64_t(voxel_bytes) == 0) {
    v.mapped = mapping;
    v.mapped_offset = size_t(offset);
  } else if (mapping && cache && order == std::array<int, 3>{1, 2, 3}) {
    // A large file in the standard order but not as kept: decoded a section (one z slice) at a time
    // into the cache, each section's pages let go behind it.
    if (info_out) *info_out = info;
    const uint64_t section = uint64_t(n[0]) * uint64_t(n[1]);
    const SliceDecoder decode = [&, section](int64_t z, std::byte* out) -> Status {
      const std::byte* p = src + uint64_t(z) * section * uint64_t(voxel_bytes);
      for (uint64_t i = 0; i < section; ++i) decode_voxel(p + i * uint64_t(voxel_bytes), out + i * out_bytes);
      mapping->release(size_t(offset + uint64_t(z) * section * uint64_t(voxel_bytes)), size_t(section * uint64_t(voxel_bytes)));
      return Ok{};
    };
    return (*cache)(std::move(v), decode, name);
  } else if (mapping && cache) {
    // A large file with permuted axes: the volume's z slices are gathered a chunk at a time (at most
    // gather_bytes of them in memory, at least one slice), each chunk from the file's voxels whose axis kz (the one that
    // becomes z) lies in it — the whole file once per chunk when kz is its column axis, in runs of
    // a row's width or a section's size otherwise.
    if (info_out) *info_out = info;
    int kz = 0;
    while (order[kz] != 3) ++kz;
    const uint64_t slice_bytes = uint64_t(v.dims[0]) * uint64_t(v.dims[1]) * out_bytes;
    const int64_t chunk = std::max<int64_t>(1, int64_t(gather_bytes / slice_bytes));
    const int64_t stride_v[3] = {1, v.dims[0], v.dims[0] * v.dims[1]};
    const int64_t step_v[3] = {stride_v[order[0] - 1], stride_v[order[1] - 1], stride_v[order[2] - 1]};
    auto gathered = std::make_shared<std::vector<std::byte>>();
    auto z_lo = std::make_shared<int64_t>(-1);
    const SliceDecoder decode = [=, &decode_voxel](int64_t z, std::byte* out) -> Status {
      if (*z_lo < 0 || z >= *z_lo + chunk) {
        *z_lo = z;
        const int64_t z1 = std::min(z + chunk, v.dims[2]);
        gathered->assign(uint64_t(z1 - z) * slice_bytes, std::byte{0});
        int64_t lo[3] = {0, 0, 0}, hi[3] = {n[0], n[1], n[2]};
        lo[kz] = z, hi[kz] = z1;
        const uint64_t section_bytes = uint64_t(n[0]) * uint64_t(n[1]) * uint64_t(voxel_bytes);
        for (int64_t s3 = lo[2]; s3 < hi[2]; ++s3) {
          for (int64_t row = lo[1]; row < hi[1]; ++row) {
            const uint64_t i0 = (uint64_t(s3) * uint64_t(n[1]) + uint64_t(row)) * uint64_t(n[0]);
            for (int64_t c = lo[0]; c < hi[0]; ++c) {
              const int64_t dst = s3 * step_v[2] + row * step_v[1] + c * step_v[0] - z * stride_v[2];
              decode_voxel(src + (i0 + uint64_t(c)) * uint64_t(voxel_bytes), gathered->data() + uint64_t(dst) * out_bytes);
            }
          }
          // Each file section's pages go once gathered from (a later chunk reads them again from the
          // page cache, not from memory this process holds).
          mapping->release(size_t(offset + uint64_t(s3) * section_bytes), size_t(section_bytes));
        }
      }
      std::memcpy(out, gathered->data() + uint64_t(z - *z_lo) * slice_bytes, slice_bytes);
      return Ok{};
    };
    return (*cache)(std::move(v), decode, name);
  } else {
    v.data.resize(count * (as_u16 ? 2 : 4));
    if (as_stored) std::memcpy(v.data.data(), src, v.data.size());
  }
  const int64_t stride[3] = {1, v.dims[0], v.dims[0] * v.dims[1]};
  const int64_t step[3] = {stride[order[0] - 1], stride[order[1] - 1], stride[order[2] - 1]};
  uint64_t i = 0;
  for (int64_t s = 0; s < (as_stored ? 0 : n[2]); ++s)
    for (int64_t row = 0; row < n[1]; ++row) {
      int64_t dst = s * step[2] + row * step[1];
      for (int64_t c = 0; c < n[0]; ++c, ++i, dst += step[0])
        decode_voxel(src + i * uint64_t(voxel_bytes), v.data.data() + uint64_t(dst) * out_bytes);
    }
  if (info_out) *info_out = info;
  return v;
}
}  // namespace

Result<scene::Volume> read_mrc(std::span<const std::byte> bytes, const std::string& name, MrcInfo* info) {
  return decode_mrc(bytes, name, info, nullptr, nullptr, 0);
}

Result<scene::Volume> read_mrc(const std::shared_ptr<const MappedFile>& mapping, const std::string& name, MrcInfo* info,
                               const MrcCache* cache, uint64_t gather_bytes) {
  return decode_mrc(mapping->bytes(), name, info, mapping, cache, gather_bytes);
}

Reader mrc_reader() {
  return {"MRC", "MRC/CCP4", 0, [](const Source& s) { return looks_like_mrc(s.head()) ? Match::strong : Match::none; },
          [](Source& s) -> Result<scene::Volume> {
            VolumeFileInfo& fi = s.info();
            MrcInfo mi;
            auto said = [&] {
              fi.header_stats = mi.stats;
              fi.notes.insert(fi.notes.end(), mi.notes.begin(), mi.notes.end());
            };
            if (s.large() && !s.gzip()) {
              // Mapped: adopted where its voxels lie as the engine keeps them, else decoded from the
              // mapping through the cache (no second copy of the file in memory either way).
              IFO_TRY(mapping, s.mapping());
              // (a permuted file gathers its slices in chunks of at most a quarter of the budget, 64 MiB)
              const uint64_t gather = std::clamp<uint64_t>(s.options().map_above / 4, 1, uint64_t(64) << 20);
              IFO_TRY(v, read_mrc(mapping, s.name(), &mi, &s.cache(), gather));
              said();
              s.note_mapped(s.path(), s.size(), v.mapped == mapping);
              return v;
            }
            IFO_TRY(bytes, s.content());
            IFO_TRY(v, read_mrc(bytes, s.name(), &mi));
            said();
            return v;
          }};
}

}  // namespace interfero::io
