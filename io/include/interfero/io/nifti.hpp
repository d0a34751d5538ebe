#pragma once
// NIfTI-1 and NIfTI-2 (.nii, .nii.gz; .hdr/.img pairs), through Debian's niftilib for the header
// semantics (pixdim, units, scaling) after the header's sizes and offsets were checked here, so the
// library never sees an inconsistent header. The data is decoded from memory (so the fuzzer sees
// exactly what a file would give), or, for a file too large to hold, from its mapping. Spacing comes from pixdim in the header's xyz unit (mm when the
// header leaves it unknown, the NIfTI convention for scanners); scl_slope/scl_inter are applied
// (data becomes float32 then). Only the first 3D volume of a 4D+ file is read, with a warning.

#include <cstddef>
#include <memory>
#include <span>
#include <string>

#include <interfero/core/error.hpp>
#include <interfero/core/mapped_file.hpp>
#include <interfero/io/decode_cache.hpp>
#include <interfero/scene/volume.hpp>

namespace interfero::io {

struct NiftiInfo {
  int version = 1;        // 1 or 2
  bool pair = false;      // header with a separate .img
  int datatype = 0;       // DT_* code
  double scl_slope = 1, scl_inter = 0;
  int64_t volumes = 1;    // dim[4] and above multiplied
};

// NIfTI-1 or -2 magic in a header of the right size (either byte order).
bool looks_like_nifti(std::span<const std::byte> bytes);
// "ni1" at 344 (NIfTI-1) or "ni2" at 4 (NIfTI-2): a .hdr whose data is a separate .img.
bool nifti_is_pair(std::span<const std::byte> bytes);
// Where the first volume's samples end in the data (the .nii, or the pair's .img), from the header
// alone; 0 when the header is not a valid one (read_nifti then says why).
uint64_t nifti_data_end(std::span<const std::byte> header);
// `bytes` is the whole .nii (or the .hdr); `image` the .img of a pair (empty for a single file).
Result<scene::Volume> read_nifti(std::span<const std::byte> bytes, const std::string& name,
                                 std::span<const std::byte> image = {}, NiftiInfo* info = nullptr);
// The same for a file too large to read whole: `header` the header's bytes (the start of the .nii,
// or the .hdr), `data` the mapped .nii or the pair's .img, gzip-compressed when `gzip` (its inflated
// bytes are then the .nii or .img). Samples that lie as the engine keeps them (uint8, uint16 or
// float32, native order, no scaling, not compressed) are used in place (scene::Volume::mapped);
// others are decoded a slice at a time, as they inflate, through `cache`.
Result<scene::Volume> read_nifti(std::span<const std::byte> header, const std::string& name,
                                 const std::shared_ptr<const MappedFile>& data, bool gzip, const DecodeCache& cache,
                                 NiftiInfo* info = nullptr);

}  // namespace interfero::io
