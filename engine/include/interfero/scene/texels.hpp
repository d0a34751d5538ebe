#pragma once
// How a volume's voxels become texel values on the device, as numbers the CPU can compute without a
// device (the references, the occupancy grid and the upload all use these): uint8 and uint16 as
// R16_UNORM (uint8 widened by 257), float as it is; and the affine map from a texel value to the
// normalised data value t = (v - lo)/(hi - lo) that the transfer function and the index map read.
#include <cstdint>

#include <interfero/scene/volume.hpp>

namespace interfero::scene {

struct VolumeNormalisation {
  double scale = 0, offset = 0;  // t = texel * scale + offset
};

// The texel value the device stores for voxel `i` (what the filter interpolates).
double stored_texel(const Volume& v, uint64_t i);
// The same for a voxel value `x` of type `type` (R16_UNORM's q / 65535 for integers, the float itself).
double stored_texel_value(VoxelType type, double x);
VolumeNormalisation normalisation(const Volume& v, const VolumeStats& stats);

}  // namespace interfero::scene
