#pragma once
// A Zarr v2 array's chunks placed into the engine's layout (x fastest), one row of chunks at a time:
// row r holds every chunk whose z index is r (and whose t and c hold the selected time point and
// channel), that is slices [r * depth, (r + 1) * depth) of the volume. What one row costs is its
// chunks' decoded bytes plus those slices, however deep the array is.
#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <vector>

#include <interfero/core/error.hpp>
#include <interfero/scene/volume.hpp>

#include "samples.hpp"
#include "zarr_codec.hpp"

namespace interfero::io::detail {

// One `.zarray`, as parsed (io/src/zarr.cpp).
struct ArrayMeta {
  std::vector<int64_t> shape, chunks;
  Sample sample = Sample::U8;
  bool swap = false;
  bool fortran = false;
  ZarrCompressor compressor;
  std::string separator = ".";
  bool has_fill = false;
  std::array<std::byte, 8> fill{};  // one sample of the dtype, native order
};

class ChunkRows {
 public:
  // ax_*: each axis's index in the array (-1: none; x and y always); `v`: the volume's dims and type.
  ChunkRows(const ArrayMeta& m, std::filesystem::path dir, std::string name, int ax_x, int ax_y, int ax_z, int ax_t,
            int ax_c, int64_t t_index, int64_t c_index, const scene::Volume& v);

  // Slices a row holds (the chunks' depth along z; 1 for a 2-D array).
  int64_t depth() const { return depth_; }
  // Slices row r holds: depth(), or fewer in the last row.
  int64_t slices(int64_t r) const { return std::min(depth_, dims_[2] - r * depth_); }
  // Row r's slices into `out` (their voxels, the last row perhaps shallower): the fill value where a
  // chunk is missing (an error when the fill value is null), else the chunk's values.
  Status decode(int64_t r, std::span<std::byte> out);
  // A hash of the array's metadata and every selected chunk's name, size and modification time
  // (absent ones included as such): what keys a decode cache of this selection.
  Result<uint64_t> fingerprint() const;

  uint64_t read = 0, missing = 0;  // chunks so far

 private:
  std::string key(const std::vector<int64_t>& at) const;
  // Calls f(chunk index) for every chunk of row r, the last axis fastest.
  template <class F>
  Status for_each_chunk(int64_t r, F&& f) const;

  const ArrayMeta& m_;
  std::filesystem::path dir_;
  std::string name_;
  int ax_x_, ax_y_, ax_z_;
  size_t nd_;
  int64_t depth_;
  std::vector<int64_t> first_, last_;  // the chunk grid's selected range per axis
  std::vector<uint64_t> stride_;       // a chunk's element stride per axis (C or F order)
  uint64_t base_ = 0;                  // the selected t and c inside a chunk
  int64_t dims_[3];
  scene::VoxelType type_;
  std::array<std::byte, 4> fill_voxel_{};
  std::vector<std::byte> decoded_, stored_;
};

}  // namespace interfero::io::detail
