#pragma once
// A volume on the device: one 3D image plus the affine map from its texel values to the
// normalised data value t = (v - lo)/(hi - lo) that the transfer function and index map read.
// uint8 and uint16 data go to R16_UNORM (lossless, and on lavapipe as fast as R8 while R8's
// filter rounds to 8 bits, see LAVAPIPE.md); float data to R32_SFLOAT.

#include <interfero/gpu/resources.hpp>
#include <interfero/scene/volume.hpp>

namespace interfero::render {

struct VolumeNormalisation {
  double scale = 0, offset = 0;  // t = texel * scale + offset
};

// The texel values the device stores for voxel `i` (what the filter interpolates), and the map.
VkFormat storage_format(scene::VoxelType t);
double stored_texel(const scene::Volume& v, uint64_t i);
VolumeNormalisation normalisation(const scene::Volume& v, const scene::VolumeStats& stats);

class VolumeTexture {
 public:
  static Result<VolumeTexture> create(gpu::Context& ctx, const scene::Volume& v, const scene::VolumeStats& stats);
  gpu::Image& image() { return image_; }
  const VolumeNormalisation& norm() const { return norm_; }

 private:
  gpu::Image image_;
  VolumeNormalisation norm_;
};

}  // namespace interfero::render
