#pragma once
// Raw volumes described by a small JSON sidecar, `<data>.json` beside the data file or the sidecar
// itself:
//   {"raw": "specimen.raw", "dims": [nx, ny, nz], "type": "uint8|int8|uint16|int16|uint32|int32|float32|float64",
//    "endian": "little|big", "spacing": [sx, sy, sz], "unit": "nm", "header_bytes": 0}
// ("raw" is needed only in a sidecar opened directly; x is fastest in the data.)

#include <filesystem>
#include <memory>
#include <span>
#include <string>

#include <interfero/core/error.hpp>
#include <interfero/core/mapped_file.hpp>
#include <interfero/io/decode_cache.hpp>
#include <interfero/scene/volume.hpp>

namespace interfero::io {

// The sidecar's text and the data's bytes (the whole data file).
Result<scene::Volume> read_raw(const std::string& sidecar_json, std::span<const std::byte> data, const std::string& name);
// The same from a mapped data file (`data` its bytes): where the voxels can be used as they lie (the
// native byte order and a type the engine keeps: uint8, uint16, float32) the volume refers to the
// mapping instead of copying it (scene::Volume::mapped); else they are decoded a slice at a time into
// `cache` (io/decode_cache.hpp) and mapped from there, or, without a cache, into memory.
Result<scene::Volume> read_raw(const std::string& sidecar_json, const std::shared_ptr<const MappedFile>& data,
                               const std::string& name, const DecodeCache* cache = nullptr);
// The data file a sidecar names ("raw"), resolved against the sidecar's folder; empty if none.
Result<std::filesystem::path> sidecar_data_file(const std::string& sidecar_json, const std::filesystem::path& sidecar);

}  // namespace interfero::io
