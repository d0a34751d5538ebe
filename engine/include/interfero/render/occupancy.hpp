#pragma once
// The empty-space grid: per cell of the brick layout (8 voxels a side; 16 skipped less: 51 against 47 ms on the peer scene), the range of normalised
// values trilinear samples inside the cell can take (the voxels of its footprint: the cell plus one
// voxel beyond each face), and from it, for the frame's channels' empty maps, which cells each
// channel can add something in (its map non-zero somewhere in the range: the transfer function's
// opacity for DVR, the index map for the OPDs). The range is computed once per volume; the
// classification is redone when a map changes (`interfero bench` reports what that costs).

#include <array>
#include <cstdint>
#include <functional>
#include <span>
#include <vector>

#include <interfero/plugin/mode_abi.h>
#include <interfero/scene/brick_layout.hpp>
#include <interfero/scene/volume.hpp>

namespace interfero::render {

struct ValueRangeGrid {
  static constexpr int64_t kCell = scene::BrickLayout::kCell;  // one layout for bricks and skipping
  std::array<int64_t, 3> cells{0, 0, 0};
  std::vector<float> lo, hi;  // normalised value range per cell, x fastest
  size_t count() const { return lo.size(); }
};

// From the texels as stored (uint16 or float32, x fastest) and the map t = clamp(v * scale +
// offset, 0, 1) of the stored value v (for R16_UNORM, v is the integer: pass scale / 65535).
ValueRangeGrid value_ranges_u16(std::span<const uint16_t> texels, const std::array<int64_t, 3>& dims, double scale,
                                double offset);
ValueRangeGrid value_ranges_f32(std::span<const float> texels, const std::array<int64_t, 3>& dims, double scale,
                                double offset);
// From the voxels as read and to_t(v), the normalised value the device reads for a voxel value v
// (through whatever conversion to texels): the same grid as from the texels, without them, for any
// to_t that does not decrease.
ValueRangeGrid value_ranges_voxels(const scene::Volume& v, const std::function<float(double)>& to_t);

// One byte a cell, bit k set where map k (a piecewise-linear map of the normalised value, a
// channel's empty map) is non-zero somewhere over the cell's range: at most 8 maps. A margin of 1e-6
// in t around each range keeps a sample the filter rounds a hair outside it classified with it.
std::vector<uint8_t> classify_cells(const ValueRangeGrid& g, const std::vector<std::vector<IfoMapPoint>>& maps);

// Per cell of a grid of `cells` (x fastest), the chessboard distance in cells to the nearest cell
// whose byte in `occ` has a bit of `mask`: 0 there, d where every cell within d - 1 of it (a cube of
// 2d - 1 cells a side) is empty for the mask; 255 at most (also when no cell is occupied), which
// only shortens a jump. The ray loop's trim jumps such a cube at one lookup: walking the empty
// cells one by one cost 11 of 58 ms on the peer's scene and 23-32 of 125 on the default scene.
std::vector<uint8_t> empty_distance(std::span<const uint8_t> occ, const std::array<int64_t, 3>& cells, uint8_t mask);

}  // namespace interfero::render
