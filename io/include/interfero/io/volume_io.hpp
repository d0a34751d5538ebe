#pragma once
// One door for every volume the tools read: picks the reader from the content, not the suffix.
// NRRD (magic "NRRD"), MRC/CCP4 ("MAP " at byte 208), NIfTI-1/2 (header size and magic), a TIFF
// (byte-order mark), one DICOM file ("DICM" at 128), any of them but TIFF/DICOM gzip-compressed;
// a folder of DICOM files or TIFF slices, or a Zarr / OME-Zarr store (io/zarr.hpp); raw data with
// a JSON sidecar (the sidecar itself, or a data file with `<file>.json` beside it).

#include <filesystem>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include <interfero/core/error.hpp>
#include <interfero/io/metaimage.hpp>
#include <interfero/io/mrc.hpp>
#include <interfero/io/nifti.hpp>
#include <interfero/io/read_progress.hpp>
#include <interfero/scene/volume.hpp>

namespace interfero::io {

struct VolumeFileInfo {
  std::string format;                    // "NRRD", "MRC", "NIfTI", "TIFF", "DICOM", "raw", "MetaImage"
  bool gzip = false;
  std::optional<MrcHeaderStats> header_stats;  // what the file says of its data (MRC)
  std::optional<NiftiInfo> nifti;
  std::optional<MetaImageInfo> metaimage;
  std::vector<std::string> notes;              // how the file was read, for `info` (a 2-D image as one slice, ...)
  std::vector<std::filesystem::path> data_files;  // files read beside it (they are inputs too)
};

struct VolumeReadOptions {
  int channel = -1;  // which channel of a multi-channel image (-1: refuse one; an OME-Zarr c axis: 0)
  // An OME-Zarr store's own multiscales level (0 the finest) and index along its t axis (-1: 0).
  int level = 0;
  int time = -1;
  // Raw data files (with a JSON sidecar), raw-encoded NRRD data and MRC files larger than this many
  // bytes are mapped, not read, where their voxels can be used as they lie (core/mapped_file.hpp): the
  // volume then costs no copy and may be larger than memory. 0: never; the default: half the host's
  // physical memory.
  uint64_t map_above = default_map_above();
  static uint64_t default_map_above();
  // Where such a file is decoded once when its voxels cannot be used as they lie (io/decode_cache.hpp;
  // an MRC file in the other byte order or a converted mode); empty: default_cache_dir().
  std::filesystem::path cache_dir;
};

// `progress` (may be null) counts the bytes read, for a progress bar on another thread.
Result<scene::Volume> open_volume(const std::filesystem::path& file, VolumeFileInfo* info = nullptr,
                                  ReadProgress* progress = nullptr, const VolumeReadOptions& options = {});

// Inflates a gzip stream, refusing to produce more than `limit` bytes (a small file must not make
// the program allocate without bound).
Result<ByteBuffer> gunzip_bounded(std::span<const std::byte> in, uint64_t limit, const std::string& name);
// The same for zlib streams too (header detected), or with `raw` for raw deflate (no header: the
// deflated DICOM transfer syntax).
Result<ByteBuffer> inflate_bounded(std::span<const std::byte> in, uint64_t limit, const std::string& name, bool raw);

}  // namespace interfero::io
