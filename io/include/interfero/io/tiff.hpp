#pragma once
// TIFF stacks with libtiff: one multi-page file, or a folder of single-page slices (sorted by the
// caller), 8/16/32-bit unsigned, signed or float grey samples, stripped or tiled, any compression
// libtiff decodes. Pages must agree in size and sample format. Spacing: ImageJ's description
// (unit=, spacing=) with XResolution/YResolution; otherwise the resolution tags in mm (inch or
// centimetre units), z taken equal to x with a warning; no resolution: voxel units.
// Files are read from memory, so the fuzzer sees exactly what a file would give; a file too large
// to hold is read from its mapping (read_tiff).

#include <cstddef>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include <interfero/core/error.hpp>
#include <interfero/core/mapped_file.hpp>
#include <interfero/io/decode_cache.hpp>
#include <interfero/scene/volume.hpp>

namespace interfero::io {

struct TiffFile {
  std::string name;
  std::span<const std::byte> bytes;
};

bool looks_like_tiff(std::span<const std::byte> bytes);
// Every page of every file, in order, becomes one z slice.
Result<scene::Volume> read_tiff_stack(const std::vector<TiffFile>& files, const std::string& name);
// One multi-page file too large to read whole, from its mapping: where every page is uncompressed,
// in strips, its samples as the engine keeps them (uint8, uint16 or float32 in the native order) and
// the pages' strips follow one another, the volume is the file's bytes in place (`in_place` says
// so); otherwise the pages are decoded one at a time through `cache` (io/decode_cache.hpp).
Result<scene::Volume> read_tiff(const std::shared_ptr<const MappedFile>& file, const std::string& name,
                                const DecodeCache& cache, bool* in_place = nullptr);

}  // namespace interfero::io
