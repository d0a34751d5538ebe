#pragma once
// A large volume whose voxels cannot be used as they lie in their file (the other byte order, a type
// the engine converts) is decoded once, a slice at a time, into a cache file in the engine's own
// layout (x fastest, native order, uint8/uint16/float32), which is then mapped: memory stays bounded
// however large the volume is, and the next open maps the cache at once.
//
// What the key sees (CacheKey): every file the decode reads — the header as well as the data file —
// each by its absolute path, device, inode, size, modification and status-change times (ns), and a
// hash of its first 64 KiB and of 8 blocks of 4 KiB spread over it; the geometry and type decoded;
// and a tag (a pyramid level, a store's fingerprint, a reader's decode parameters). An edit of a
// header, a copy with the old mtime (`touch -r`, `cp -p`, `rsync -a`: each changes the ctime or the
// inode) and a same-size rewrite are all seen. What it cannot see: an edit that keeps the inode,
// size, both times and the sampled bytes, which only a process that can set the ctime (the system
// clock) could make; `interfero cache --clear` removes such a decode.
//
// What a cache file holds is checked too (CacheSum): beside each ".voxels" a ".sum" holds the XXH3
// of every 256 KiB block and of the whole; an open hashes the first, the last and 14 random blocks
// (16 blocks, 4 MiB, whatever the file's size), `interfero cache --verify` every byte. A mismatch
// decodes again with a warning. Files are written through AtomicFile (core/atomic_file.hpp).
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

// A file's identity as the key sees it (above); a missing file gives its path and "missing".
std::string file_identity(const std::filesystem::path& file);

// Every input of a decode. `files[0]` names the cache's file.
struct CacheKey {
  std::vector<std::filesystem::path> files;
  std::string params;  // what else decides the decoded voxels (a reader's decode parameters)
};

// The cache's file for the key as a volume of v's geometry and type: `tag` names what of it (""
// its voxels, "L2" a pyramid level, "stats" their statistics), `suffix` the kind (".voxels",
// ".json").
std::filesystem::path cache_path(const CacheKey& key, const scene::Volume& v, const std::filesystem::path& cache_dir,
                                 const std::string& tag, const std::string& suffix);

// Writes slice z's voxels (dims[0] * dims[1] of the volume's type) to `out`; called for z = 0, 1, …
// in order, once each, so a decoder may read its source as a stream. An error (a truncated or
// corrupt stream) stops the decode.
using SliceDecoder = std::function<Status(int64_t z, std::byte* out)>;

// `v`: the volume's geometry and type (no voxels). Returns it mapped from the cache file, decoding
// into the cache first when it is not there, or not whole, or not what its checksums say; an error
// names the cache file when it cannot be written (a full disk), or is the decoder's, and leaves
// nothing behind. `tag` names what of the source this is when not its voxels (a pyramid level:
// "L2"); it is part of the key and the name.
Result<scene::Volume> decode_through_cache(const CacheKey& key, scene::Volume v, const SliceDecoder& decode,
                                           const std::filesystem::path& cache_dir, std::vector<std::string>* notes,
                                           const std::string& tag = "");

// decode_through_cache bound to a cache folder and to the file opened (the header): what a reader is
// handed when it may decode a large file there rather than into memory. `source`: the file whose
// bytes are decoded (a detached header's data file), keyed with the header.
using DecodeCache = std::function<Result<scene::Volume>(scene::Volume, const SliceDecoder&,
                                                        const std::filesystem::path& source)>;

// Refuses, with the figures, a decode of `bytes` into `cache_dir` that would leave less than 1 GiB
// free on its disk (what a hostile header's shape would otherwise fill). `what` names the source.
Status check_cache_room(const std::filesystem::path& cache_dir, uint64_t bytes, const std::string& what);

// A ".voxels" file against its ".sum": every block (`full`) or the sampled ones. An error says which
// block differs, or that the sum is missing or damaged.
Status verify_cache_file(const std::filesystem::path& voxels, bool full);

// Text `json` kept in the cache with its own checksum, and read back only when that matches (a
// missing, damaged or edited file gives nothing).
Status write_checked_json(const std::filesystem::path& file, const std::string& json);
Result<std::string> read_checked_json(const std::filesystem::path& file);

}  // namespace interfero::io
