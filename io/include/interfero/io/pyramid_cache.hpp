#pragma once
// A volume's coarser levels (scene/pyramid.hpp) where they are kept: a volume mapped from a file
// (too large to hold) has each level built once, in one pass over the level above it, into the decode
// cache beside its decoded voxels (io/decode_cache.hpp, tagged "L1", "L2", …) and mapped from there,
// so a later open shows a coarse level at once; a volume in memory has its levels made in memory.
#include <filesystem>
#include <string>
#include <vector>

#include <interfero/core/error.hpp>
#include <interfero/scene/volume.hpp>

namespace interfero::io {

// Level `level` (0: `full` itself, which is then copied only if in memory) of the volume read from
// `source`; an input error when the level is not one of scene::level_count(full.dims, 1) levels (down to one voxel).
Result<scene::Volume> volume_level(const std::filesystem::path& source, const scene::Volume& full, int level,
                                   const std::filesystem::path& cache_dir, std::vector<std::string>* notes);

// The full resolution's value statistics, for a level that renders with the full resolution's
// normalisation and medium: a mapped volume's computed once (one pass) and kept in the decode cache
// (".stats.json"), then read from there; a volume in memory's computed.
Result<scene::VolumeStats> full_resolution_stats(const std::filesystem::path& source, const scene::Volume& full,
                                                 const std::filesystem::path& cache_dir, std::vector<std::string>* notes);

}  // namespace interfero::io
