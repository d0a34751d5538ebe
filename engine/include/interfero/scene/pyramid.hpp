#pragma once
// A volume at coarser resolutions, for showing a large one at once and refining: level k + 1 halves
// every axis of level k (rounding up; an axis of one voxel stays one), each of its voxels the mean of
// the up to 2 x 2 x 2 voxels it covers (uint8/uint16 rounded to nearest, float32 in double then
// rounded once). The box stays the same: the spacing along an axis of n voxels grows by n / ceil(n/2),
// so a coarse render frames and integrates over the same lengths as the full one. Means keep an
// integral along a ray to first order (the OPD is a line integral of a function of the value): what
// a level costs in OPD is measured, not assumed (bench --levels).

#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

#include <interfero/scene/volume.hpp>

namespace interfero::scene {

std::array<int64_t, 3> level_dims(std::array<int64_t, 3> dims, int level);
// The levels there are: down to where no axis has more than `coarsest_edge` voxels (at least 1).
int level_count(std::array<int64_t, 3> dims, int64_t coarsest_edge = 32);

// The preview's level: the finest whose voxels take at most `most` bytes, when level 0 takes more
// than four times that; else 0. `level_bytes`: each level's, finest first.
int preview_level(const std::vector<uint64_t>& level_bytes, uint64_t most);

// The next coarser level's geometry and type, no voxels.
Volume coarser_geometry(const Volume& fine);
// Slice z of the next coarser level, from the fine volume's slices 2z and 2z + 1 (which a mapped
// volume then lets go: a level is built in one pass over the fine one with a bounded footprint).
void downsample_slice(const Volume& fine, int64_t z, std::byte* out);
// The whole next level, in memory.
Volume downsample(const Volume& fine);

}  // namespace interfero::scene
