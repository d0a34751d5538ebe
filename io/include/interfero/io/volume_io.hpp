#pragma once
// One door for every volume the tools read: picks the reader from the content, never the suffix,
// through the registry of formats (io/reader.hpp): NRRD, MetaImage, MRC/CCP4, NIfTI-1/2, DICOM,
// TIFF, raw data with a JSON sidecar (any of them gzip-compressed but NRRD, whose data is what it
// compresses); a folder of DICOM or TIFF slices, or a Zarr / OME-Zarr store.

#include <filesystem>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include <interfero/core/error.hpp>
#include <interfero/io/read_progress.hpp>
#include <interfero/io/volume_info.hpp>
#include <interfero/scene/volume.hpp>

namespace interfero::io {

// `progress` (may be null) counts the bytes read, for a progress bar on another thread.
Result<scene::Volume> open_volume(const std::filesystem::path& file, VolumeFileInfo* info = nullptr,
                                  ReadProgress* progress = nullptr, const VolumeReadOptions& options = {});

// Inflates a gzip stream, refusing to produce more than `limit` bytes (a small file must not make
// the program allocate without bound).
Result<ByteBuffer> gunzip_bounded(std::span<const std::byte> in, uint64_t limit, const std::string& name);
bool is_gzip(std::span<const std::byte> bytes);
// The same for zlib streams too (header detected), or with `raw` for raw deflate (no header: the
// deflated DICOM transfer syntax).
Result<ByteBuffer> inflate_bounded(std::span<const std::byte> in, uint64_t limit, const std::string& name, bool raw);

}  // namespace interfero::io
