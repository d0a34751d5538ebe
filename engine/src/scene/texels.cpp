#include <interfero/scene/texels.hpp>

namespace interfero::scene {

double stored_texel(const Volume& v, uint64_t i) {
  switch (v.type) {
    case VoxelType::U8: return double(float(v.value(i) * 257.0 / 65535.0));
    case VoxelType::U16: return double(float(v.value(i) / 65535.0));
    case VoxelType::F32: return v.value(i);
  }
  return 0;
}

VolumeNormalisation normalisation(const Volume& v, const VolumeStats& s) {
  VolumeNormalisation n;
  const double range = s.max - s.min;
  if (!(range > 0)) return n;  // constant volume: t = 0 everywhere
  const double texel_unit = v.type == VoxelType::U8 ? 255.0 : v.type == VoxelType::U16 ? 65535.0 : 1.0;
  n.scale = texel_unit / range;
  n.offset = -s.min / range;
  return n;
}

}  // namespace interfero::scene
