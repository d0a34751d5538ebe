#pragma once
// OME-Zarr (NGFF 0.4) and plain Zarr v2 arrays, read from a folder: `.zattrs` with `multiscales`
// (axes t, c, z, y, x — the last three spatial; units; each level's `coordinateTransformations`
// scale giving the spacing) over one `.zarray` per level, or a bare `.zarray`. Chunks: uncompressed,
// zlib, gzip, zstd or blosc (io/src/zarr_codec.hpp), C or F order, either `dimension_separator`; a
// missing chunk is the array's fill value (a null fill value is then an error). Every size the
// metadata promises is checked before anything is allocated.
#include <filesystem>
#include <string>
#include <vector>

#include <interfero/core/error.hpp>
#include <interfero/io/volume_info.hpp>
#include <interfero/scene/volume.hpp>

namespace interfero::io {

struct ZarrInfo {
  bool ome = false;           // multiscales metadata (else a bare array)
  int levels = 1;             // datasets in the multiscales
  int level = 0;              // the one read
  std::vector<std::string> axes;  // e.g. {"t", "c", "z", "y", "x"}
  std::string compressor;     // "none", "zlib", "gzip", "zstd", "blosc (lz4, byte shuffle)"
  std::vector<std::string> notes;
};

// A folder holding `.zarray`, or `.zattrs` with multiscales (or `.zgroup` beside it).
bool looks_like_zarr(const std::filesystem::path& dir);
// Each level's bytes of voxels (one time point and channel, as the engine keeps them), from the
// metadata alone: what the viewer's preview chooses by. Empty when the metadata does not read
// (read_zarr then says why).
std::vector<uint64_t> zarr_level_bytes(const std::filesystem::path& dir);
// options.level: the multiscales dataset (0 the finest); options.time, options.channel: the index
// along a t or c axis (-1: the first, 0). A selection larger than options.map_above is decoded a
// row of chunks at a time into the decode cache (options.cache_dir) and mapped from there; a
// smaller one is read into memory.
Result<scene::Volume> read_zarr(const std::filesystem::path& dir, const VolumeReadOptions& options, ZarrInfo* info = nullptr);

}  // namespace interfero::io
