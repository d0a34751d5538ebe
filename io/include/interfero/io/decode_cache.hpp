#pragma once
// A large volume whose voxels cannot be used as they lie in their file (the other byte order, a type
// the engine converts) is decoded once, a slice at a time, into a cache file in the engine's own
// layout (x fastest, native order, uint8/uint16/float32), which is then mapped: memory stays bounded
// however large the volume is, and the next open maps the cache at once. The cache's name holds a
// hash of the source's absolute path, size and modification time, so an edited file is decoded
// again; it is written beside a ".part" and renamed when whole, so a run that stops leaves no
// half-written cache that would be taken for a whole one.
#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include <interfero/core/error.hpp>
#include <interfero/scene/volume.hpp>

namespace interfero::io {

// $XDG_CACHE_HOME/interfero, else $HOME/.cache/interfero, else /tmp/interfero-cache.
std::filesystem::path default_cache_dir();

// Writes slice z's voxels (dims[0] * dims[1] of the volume's type) to `out`.
using SliceDecoder = std::function<void(int64_t z, std::byte* out)>;

// `v`: the volume's geometry and type (no voxels). Returns it mapped from the cache file, decoding
// into the cache first when it is not there yet; an error names the cache file when it cannot be
// written (a full disk) and removes what was written.
Result<scene::Volume> decode_through_cache(const std::filesystem::path& source, scene::Volume v, const SliceDecoder& decode,
                                           const std::filesystem::path& cache_dir, std::vector<std::string>* notes);

}  // namespace interfero::io
