#include <interfero/scene/texels.hpp>

namespace interfero::scene {

double stored_texel_value(VoxelType type, double x) {
  switch (type) {
    case VoxelType::U8: return double(float(x * 257.0 / 65535.0));
    case VoxelType::U16: return double(float(x / 65535.0));
    case VoxelType::F32: return x;
  }
  return 0;
}

double stored_texel(const Volume& v, uint64_t i) { return stored_texel_value(v.type, v.value(i)); }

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
