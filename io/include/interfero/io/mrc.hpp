#pragma once
// MRC/CCP4 maps and tomograms (MRC2014; read by hand, the format is small): modes 0 (int8),
// 1 (int16), 2 (float32), 6 (uint16) and 12 (float16); MAPC/MAPR/MAPS axis orders (a permuted file
// comes out in x, y, z order); NXSTART/NYSTART/NZSTART; the extended header (NSYMBT, EXTTYP);
// MACHST endianness; spacing from CELLA / MX.. in angstrom. Readers work on bytes in memory (the
// caller decompresses .gz), so the fuzzer sees exactly what a file would give.

#include <cstddef>
#include <functional>
#include <optional>
#include <span>
#include <memory>
#include <string>
#include <vector>

#include <interfero/core/error.hpp>
#include <interfero/core/mapped_file.hpp>
#include <interfero/io/decode_cache.hpp>
#include <interfero/scene/volume.hpp>

namespace interfero::io {

struct MrcHeaderStats {
  double dmin = 0, dmax = 0, dmean = 0, rms = 0;
};

struct MrcInfo {
  int mode = 0;
  std::array<int, 3> start{0, 0, 0};  // NXSTART, NYSTART, NZSTART
  std::array<int, 3> axis_order{1, 2, 3};  // MAPC, MAPR, MAPS
  int extended_header_bytes = 0;
  std::string exttyp;
  bool big_endian = false;
  MrcHeaderStats stats;
  std::vector<std::string> notes;  // how the header was read, for `info` (an unset cell, ...)
};

Result<scene::Volume> read_mrc(std::span<const std::byte> bytes, const std::string& name, MrcInfo* info = nullptr);
// Where a mapped file's voxels go when they cannot be used as they lie: the volume's geometry and a
// decoder of its slices (io/decode_cache.hpp's decode_through_cache, bound to the file).
using MrcCache = DecodeCache;
// The same from a mapped file (`bytes` its bytes): where the voxels lie as the engine keeps them
// (mode 2 or 6, the file's axis order x, y, z, native byte order) the volume refers to the mapping
// (scene::Volume::mapped) instead of copying it; else, with `cache`, they are decoded through it (a
// section at a time in the standard order, when permuted a chunk of at most `gather_bytes` of slices
// gathered at a time); else decoded from the mapping into memory.
Result<scene::Volume> read_mrc(const std::shared_ptr<const MappedFile>& mapping, const std::string& name,
                               MrcInfo* info = nullptr, const MrcCache* cache = nullptr,
                               uint64_t gather_bytes = uint64_t(64) << 20);
bool looks_like_mrc(std::span<const std::byte> bytes);

}  // namespace interfero::io
