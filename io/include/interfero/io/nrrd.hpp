#pragma once
// NRRD volumes (http://teem.sourceforge.net/nrrd/format.html): attached (.nrrd) and detached
// (.nhdr + data file) headers, raw and gzip encodings, little and big endian, 2-D and 3-D scalar data,
// spacings / space directions. Integer types wider than 16 bits, signed types and doubles are
// converted to float32 (the device stores uint8/uint16 as R16 and everything else as R32F).

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include <interfero/core/error.hpp>
#include <interfero/io/decode_cache.hpp>
#include <interfero/io/read_progress.hpp>
#include <interfero/scene/volume.hpp>

namespace interfero::io {

// A 2-D NRRD is read as a one-slice volume, saying so in `notes`. Raw data of more than `map_above`
// bytes (0: never) whose voxels lie as the engine keeps them (uint8, uint16 or float32 in the native
// byte order) is mapped, not read (scene::Volume::mapped), attached or detached; other data of more
// than `map_above` bytes (gzip, the other byte order, a converted type) is decoded a slice at a time
// through `cache` when one is given (io/decode_cache.hpp), else read.
Result<scene::Volume> read_nrrd(const std::filesystem::path& file, ReadProgress* progress = nullptr,
                                std::vector<std::string>* notes = nullptr, uint64_t map_above = 0,
                                const DecodeCache* cache = nullptr);
// Writes an attached NRRD, raw or gzip; refuses to overwrite `protect` (the input's path).
Status write_nrrd(const std::filesystem::path& file, const scene::Volume& v, bool gzip);

}  // namespace interfero::io
