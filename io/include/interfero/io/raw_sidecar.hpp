#pragma once
// Raw volumes described by a small JSON sidecar, `<data>.json` beside the data file or the sidecar
// itself:
//   {"raw": "specimen.raw", "dims": [nx, ny, nz], "type": "uint8|int8|uint16|int16|uint32|int32|float32|float64",
//    "endian": "little|big", "spacing": [sx, sy, sz], "unit": "nm", "header_bytes": 0}
// ("raw" is needed only in a sidecar opened directly; x is fastest in the data.)

#include <filesystem>
#include <span>
#include <string>

#include <interfero/core/error.hpp>
#include <interfero/scene/volume.hpp>

namespace interfero::io {

// The sidecar's text and the data's bytes (the whole data file).
Result<scene::Volume> read_raw(const std::string& sidecar_json, std::span<const std::byte> data, const std::string& name);
// The data file a sidecar names ("raw"), resolved against the sidecar's folder; empty if none.
Result<std::filesystem::path> sidecar_data_file(const std::string& sidecar_json, const std::filesystem::path& sidecar);

}  // namespace interfero::io
