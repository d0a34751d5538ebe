#include "zarr_rows.hpp"

#include <interfero/io/decode_cache.hpp>

#include <fmt/format.h>

#include <algorithm>
#include <cstring>
#include <fstream>

namespace fs = std::filesystem;

namespace interfero::io::detail {

ChunkRows::ChunkRows(const ArrayMeta& m, fs::path dir, std::string name, int ax_x, int ax_y, int ax_z, int ax_t, int ax_c,
                     int64_t t_index, int64_t c_index, const scene::Volume& v)
    : m_(m), dir_(std::move(dir)), name_(std::move(name)), ax_x_(ax_x), ax_y_(ax_y), ax_z_(ax_z), nd_(m.shape.size()),
      depth_(ax_z >= 0 ? m.chunks[size_t(ax_z)] : 1), first_(nd_), last_(nd_), stride_(nd_),
      dims_{v.dims[0], v.dims[1], v.dims[2]}, type_(v.type) {
  for (size_t a = 0; a < nd_; ++a) {
    first_[a] = 0;
    last_[a] = (m.shape[a] + m.chunks[a] - 1) / m.chunks[a] - 1;
  }
  // C order: the last index fastest; F order: the first.
  uint64_t s = 1;
  for (size_t k = 0; k < nd_; ++k) {
    const size_t a = m.fortran ? k : nd_ - 1 - k;
    stride_[a] = s;
    s *= uint64_t(m.chunks[a]);
  }
  if (ax_t >= 0) {
    first_[size_t(ax_t)] = last_[size_t(ax_t)] = t_index / m.chunks[size_t(ax_t)];
    base_ += uint64_t(t_index % m.chunks[size_t(ax_t)]) * stride_[size_t(ax_t)];
  }
  if (ax_c >= 0) {
    first_[size_t(ax_c)] = last_[size_t(ax_c)] = c_index / m.chunks[size_t(ax_c)];
    base_ += uint64_t(c_index % m.chunks[size_t(ax_c)]) * stride_[size_t(ax_c)];
  }
  // The fill value as a voxel, converted as every other sample is.
  decode_samples_to(fill_voxel_.data(), type_, m.fill.data(), 1, m.sample, false, {});
}

std::string ChunkRows::key(const std::vector<int64_t>& at) const {
  std::string k;
  for (size_t a = 0; a < nd_; ++a) k += (a ? m_.separator : "") + std::to_string(at[a]);
  return k;
}

template <class F>
Status ChunkRows::for_each_chunk(int64_t r, F&& f) const {
  std::vector<int64_t> lo = first_, hi = last_;
  if (ax_z_ >= 0) lo[size_t(ax_z_)] = hi[size_t(ax_z_)] = r;
  std::vector<int64_t> at = lo;
  for (;;) {
    IFO_TRY_STATUS(f(at));
    size_t a = nd_;
    for (;;) {
      if (a == 0) return Ok{};
      --a;
      if (++at[a] <= hi[a]) break;
      at[a] = lo[a];
    }
  }
}

Status ChunkRows::decode(int64_t r, std::span<std::byte> out) {
  const size_t vs = scene::voxel_type_size(type_);
  const uint64_t sb = uint64_t(sample_bytes(m_.sample));
  for (size_t i = 0; i < out.size(); i += vs) std::memcpy(out.data() + i, fill_voxel_.data(), vs);
  uint64_t chunk_values = 1;
  for (auto c : m_.chunks) chunk_values *= uint64_t(c);
  const int64_t cx = m_.chunks[size_t(ax_x_)], cy = m_.chunks[size_t(ax_y_)];
  const uint64_t sx = stride_[size_t(ax_x_)], sy = stride_[size_t(ax_y_)], sz = ax_z_ >= 0 ? stride_[size_t(ax_z_)] : 0;
  return for_each_chunk(r, [&](const std::vector<int64_t>& at) -> Status {
    const std::string k = key(at);
    const fs::path file = dir_ / k;
    std::error_code ec;
    if (!fs::is_regular_file(file, ec)) {
      if (!m_.has_fill) return input_error(fmt::format("{}: chunk {} is missing and the fill value is null", name_, k));
      ++missing;
      return Ok{};
    }
    std::ifstream f(file, std::ios::binary | std::ios::ate);
    const auto size = f ? int64_t(f.tellg()) : -1;
    if (size < 0) return input_error(fmt::format("{}: chunk {} cannot be read", name_, k));
    // (no compressor makes more of a chunk than its bytes and a small header: zlib and zstd add well
    // under 1 %, blosc 16 bytes a block; a larger file is not a chunk, and is not read into memory)
    const uint64_t most = chunk_values * sb + chunk_values * sb / 8 + 65536;
    if (uint64_t(size) > most)
      return input_error(fmt::format("{}: chunk {} holds {} bytes, more than any compressor makes of {}", name_, k, size,
                                     chunk_values * sb));
    stored_.resize(size_t(size));
    f.seekg(0);
    f.read(reinterpret_cast<char*>(stored_.data()), size);
    if (f.gcount() != size) return input_error(fmt::format("{}: chunk {} cannot be read", name_, k));
    decoded_.resize(chunk_values * sb);
    IFO_TRY_STATUS(decode_zarr_chunk(m_.compressor, stored_, decoded_, fmt::format("{}: chunk {}", name_, k)));
    ++read;
    // The chunk's part inside the array: runs along x, one per (z, y) of it.
    const int64_t x0 = at[size_t(ax_x_)] * cx, y0 = at[size_t(ax_y_)] * cy;
    const int64_t nx = std::min(cx, dims_[0] - x0), ny = std::min(cy, dims_[1] - y0);
    const int64_t nz = slices(r);
    for (int64_t zz = 0; zz < nz; ++zz)
      for (int64_t yy = 0; yy < ny; ++yy) {
        const uint64_t src = base_ + uint64_t(zz) * sz + uint64_t(yy) * sy;
        std::byte* dst = out.data() + ((uint64_t(zz) * uint64_t(dims_[1]) + uint64_t(y0 + yy)) * uint64_t(dims_[0]) + uint64_t(x0)) * vs;
        if (sx == 1) {
          decode_samples_to(dst, type_, decoded_.data() + src * sb, uint64_t(nx), m_.sample, m_.swap, {});
        } else {
          for (int64_t xx = 0; xx < nx; ++xx)
            decode_samples_to(dst + uint64_t(xx) * vs, type_, decoded_.data() + (src + uint64_t(xx) * sx) * sb, 1, m_.sample,
                              m_.swap, {});
        }
      }
    return Ok{};
  });
}

Result<uint64_t> ChunkRows::fingerprint() const {
  // A file of the array as "name|size|mtime;".
  auto file_key = [&](const std::string& name, const fs::path& file) -> std::string {
    std::error_code ec;
    const auto size = fs::file_size(file, ec);
    if (ec) return "";
    return fmt::format("{}|{}|{};", name, size, fs::last_write_time(file, ec).time_since_epoch().count());
  };
  uint64_t h = cache_hash("");
  for (const char* meta : {".zarray", ".zattrs"}) h = cache_hash(file_key(meta, dir_ / meta), h);
  // One listing of the array's folder (its sub-folders too for the "/" separator): the selected
  // chunks that exist, each stat'ed once; an absent one is absent from the list. (A stat per
  // possible chunk name costs the shape's chunk count, a billion for a hostile .zarray.)
  const bool nested = m_.separator == "/";
  std::vector<std::string> present;
  std::error_code ec;
  auto consider = [&](const fs::path& file) {
    const std::string rel = file.lexically_relative(dir_).generic_string();
    std::vector<int64_t> at;
    size_t pos = 0;
    for (size_t a = 0; a < nd_; ++a) {
      const size_t end = a + 1 < nd_ ? rel.find(m_.separator, pos) : rel.size();
      if (end == std::string::npos || end == pos || end - pos > 9) return;
      int64_t i = 0;
      for (size_t c = pos; c < end; ++c) {
        if (rel[c] < '0' || rel[c] > '9') return;
        i = i * 10 + (rel[c] - '0');
      }
      if (i < first_[a] || i > last_[a]) return;
      at.push_back(i);
      pos = end + m_.separator.size();
    }
    if (key(at) == rel) present.push_back(file_key(rel, file));
  };
  if (nested) {
    for (auto it = fs::recursive_directory_iterator(dir_, ec); !ec && it != fs::recursive_directory_iterator(); it.increment(ec)) {
      if (it.depth() >= int(nd_)) it.disable_recursion_pending();
      if (it->is_regular_file(ec)) consider(it->path());
    }
  } else {
    for (const auto& e : fs::directory_iterator(dir_, ec))
      if (e.is_regular_file(ec)) consider(e.path());
  }
  if (ec) return input_error(fmt::format("{}: its folder {} cannot be listed ({})", name_, dir_.string(), ec.message()));
  std::sort(present.begin(), present.end());
  for (const auto& p : present) h = cache_hash(p, h);
  return h;
}

}  // namespace interfero::io::detail
