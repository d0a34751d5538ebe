#include <interfero/scene/brick_layout.hpp>

#include <algorithm>

namespace interfero::scene {

Result<BrickLayout> plan_bricks(const std::array<int64_t, 3>& dims, uint64_t bpv, uint64_t max_side,
                                uint64_t max_piece_bytes, const std::vector<int64_t>& z_cuts) {
  BrickLayout L;
  L.dims = dims;
  const uint64_t total = uint64_t(dims[0]) * uint64_t(dims[1]) * uint64_t(dims[2]) * bpv;
  int over = 0;
  for (int a = 0; a < 3; ++a)
    if (uint64_t(dims[a]) > max_side) {
      ++over;
      L.axis = a;
    }
  std::vector<int64_t> bounds = {0};  // pieces never straddle these (a split render's slabs)
  for (int64_t c : z_cuts)
    if (c > bounds.back() && c < dims[2]) bounds.push_back(c);
  if (bounds.size() > 1) {
    if (over == 1 && L.axis != 2)
      return input_error(fmt::format("a render split over processes cuts the volume along z; this one ({}x{}x{} voxels) "
                                     "exceeds the device's 3D image limit of {} along {}",
                                     dims[0], dims[1], dims[2], max_side, "xyz"[L.axis]));
    L.axis = 2;
  }
  bounds.push_back(dims[L.axis]);
  if (over == 0 && total <= max_piece_bytes) {
    L.cuts = bounds;
    return L;
  }
  if (over > 1)
    return input_error(fmt::format("the volume is {}x{}x{} voxels: more than one side exceeds this device's 3D image "
                                   "limit of {}; bricks are cut along one axis only",
                                   dims[0], dims[1], dims[2], max_side));
  const int a = L.axis;
  uint64_t slab = bpv;  // bytes of one voxel-thick slice across the cut axis
  for (int b = 0; b < 3; ++b)
    if (b != a) slab *= uint64_t(dims[b]);
  // Thickest piece (owned voxels) that fits with its two halo slices, in whole cells if it can be.
  const int64_t fit_bytes = int64_t(max_piece_bytes / slab) - 2 * BrickLayout::kHalo;
  const int64_t fit_side = int64_t(max_side) - 2 * BrickLayout::kHalo;
  int64_t t = std::min(fit_bytes, fit_side);
  if (t < 1)
    return input_error(fmt::format("one {}-voxel slice across the volume's {} axis takes {} MiB, more than a brick may "
                                   "({} MiB)",
                                   dims[a], "xyz"[a], slab >> 20, max_piece_bytes >> 20));
  if (t >= BrickLayout::kCell) t -= t % BrickLayout::kCell;
  for (size_t k = 0; k + 1 < bounds.size(); ++k)
    for (int64_t c = bounds[k]; c < bounds[k + 1]; c += t) L.cuts.push_back(c);
  L.cuts.push_back(dims[a]);
  return L;
}

}  // namespace interfero::scene
