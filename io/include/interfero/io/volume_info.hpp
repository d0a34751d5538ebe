#pragma once
// What a volume read is asked (VolumeReadOptions) and what it found out (VolumeFileInfo, for `info`
// and for the tools' list of inputs).
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <interfero/io/metaimage.hpp>
#include <interfero/io/mrc.hpp>
#include <interfero/io/nifti.hpp>

namespace interfero::io {

struct VolumeFileInfo {
  std::string format;                    // the reader's name: "NRRD", "MRC", "NIfTI", "TIFF", "DICOM", "raw", ...
  bool gzip = false;
  std::optional<MrcHeaderStats> header_stats;  // what the file says of its data (MRC)
  std::optional<NiftiInfo> nifti;
  std::optional<MetaImageInfo> metaimage;
  std::vector<std::string> notes;              // how the file was read, for `info` (a 2-D image as one slice, ...)
  std::vector<std::filesystem::path> data_files;  // files read beside it (they are inputs too)
};

// Every reader honours these or refuses them by name (io/reader.hpp: a reader declares the ones
// that select within its data: channel, level, time).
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

}  // namespace interfero::io
