#pragma once
// A large volume whose voxels cannot be used as they lie in their file (the other byte order, a type
// the engine converts) is decoded once, a slice at a time, into a cache file in the engine's own
// layout (x fastest, native order, uint8/uint16/float32), which is then mapped: memory stays bounded
// however large the volume is, and the next open maps the cache at once. The cache's name holds a
// hash of the source's absolute path, size and modification time, so an edited file is decoded
// again; it is written as a ".part<pid>" beside it and renamed when whole, so a run that stops
// leaves no half-written cache that would be taken for a whole one, and two processes decoding the
// same file at once do not write into one file.
#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <string_view>
#include <vector>

#include <interfero/core/error.hpp>
#include <interfero/scene/volume.hpp>

namespace interfero::io {

// FNV-1a: the hash the cache's names are keyed by (stable across runs and builds).
uint64_t cache_hash(std::string_view s, uint64_t h = 1469598103934665603ull);

// $XDG_CACHE_HOME/interfero, else $HOME/.cache/interfero, else /tmp/interfero-cache.
std::filesystem::path default_cache_dir();

// The cache's file for `source` as a volume of v's geometry and type: `tag` names what of it (""
// its voxels, "L2" a pyramid level, "stats" their statistics), `suffix` the kind (".voxels",
// ".json"). The name holds a hash of the source's absolute path, size and modification time.
std::filesystem::path cache_path(const std::filesystem::path& source, const scene::Volume& v,
                                 const std::filesystem::path& cache_dir, const std::string& tag, const std::string& suffix);

// Writes slice z's voxels (dims[0] * dims[1] of the volume's type) to `out`; called for z = 0, 1, …
// in order, once each, so a decoder may read its source as a stream. An error (a truncated or
// corrupt stream) stops the decode.
using SliceDecoder = std::function<Status(int64_t z, std::byte* out)>;

// `v`: the volume's geometry and type (no voxels). Returns it mapped from the cache file, decoding
// into the cache first when it is not there yet; an error names the cache file when it cannot be
// written (a full disk), or is the decoder's, and removes what was written. `tag` names what of the
// source this is when not its voxels (a pyramid level: "L2"); it is part of the key and the name.
Result<scene::Volume> decode_through_cache(const std::filesystem::path& source, scene::Volume v, const SliceDecoder& decode,
                                           const std::filesystem::path& cache_dir, std::vector<std::string>* notes,
                                           const std::string& tag = "");

// decode_through_cache bound to a cache folder: what a reader is handed when it may decode a large
// file there rather than into memory. `source`: the file whose bytes are decoded (a detached header's
// data file, not the header), which keys the cache.
using DecodeCache =
    std::function<Result<scene::Volume>(scene::Volume, const SliceDecoder&, const std::filesystem::path& source)>;

}  // namespace interfero::io
