#pragma once
// How a volume too large for one device image is cut: into pieces along one axis, each owning a
// range of whole cells of the empty-space grid (kCell voxels a side), with one voxel of halo on
// each inner face so trilinear filtering near a cut reads the same texels as one image would.
// One axis only, so that every ray meets the pieces in index order (or its reverse): compositing
// brick after brick is then exactly the single-image front-to-back order.

#include <array>
#include <cstdint>
#include <vector>

#include <interfero/core/error.hpp>

namespace interfero::scene {

struct BrickLayout {
  static constexpr int64_t kCell = 8;  // voxels a side of the empty-space grid's cells
  static constexpr int64_t kHalo = 1;  // voxels of overlap on each inner face

  std::array<int64_t, 3> dims{0, 0, 0};
  int axis = 2;                 // the axis the cuts are across
  std::vector<int64_t> cuts;    // piece k owns voxels [cuts[k], cuts[k+1]) along `axis`
  size_t pieces() const { return cuts.empty() ? 0 : cuts.size() - 1; }
  // The voxels piece k's image holds along `axis` (its range plus the halo, inside the volume).
  int64_t texture_lo(size_t k) const { return cuts[k] > 0 ? cuts[k] - kHalo : 0; }
  int64_t texture_hi(size_t k) const { return cuts[k + 1] < dims[axis] ? cuts[k + 1] + kHalo : dims[axis]; }
  std::array<int64_t, 3> texture_dims(size_t k) const {
    auto d = dims;
    d[axis] = texture_hi(k) - texture_lo(k);
    return d;
  }
  // The longest piece's image along `axis`: what a streaming slot must hold.
  int64_t max_texture_length() const {
    int64_t m = 0;
    for (size_t k = 0; k < pieces(); ++k) m = m > texture_hi(k) - texture_lo(k) ? m : texture_hi(k) - texture_lo(k);
    return m;
  }
};

// One piece when the volume fits (every side <= max_side, bytes <= max_piece_bytes); otherwise
// pieces along the axis that exceeds max_side (an error when two do), or along z (the slowest in
// memory, so each piece is one contiguous range of the host data), as thick as max_piece_bytes
// allows in whole cells. `z_cuts`: slices where a piece must end (a split render's slab bounds):
// the pieces are then along z, cut at least there.
Result<BrickLayout> plan_bricks(const std::array<int64_t, 3>& dims, uint64_t bytes_per_voxel, uint64_t max_side,
                                uint64_t max_piece_bytes, const std::vector<int64_t>& z_cuts = {});

}  // namespace interfero::scene
