#include <interfero/scene/pyramid.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <type_traits>

namespace interfero::scene {

std::array<int64_t, 3> level_dims(std::array<int64_t, 3> dims, int level) {
  for (int k = 0; k < level; ++k)
    for (auto& d : dims) d = (d + 1) / 2;
  return dims;
}

int level_count(std::array<int64_t, 3> dims, int64_t coarsest_edge) {
  int levels = 1;
  while (std::max({dims[0], dims[1], dims[2]}) > std::max<int64_t>(1, coarsest_edge)) {
    dims = level_dims(dims, 1);
    ++levels;
  }
  return levels;
}

int preview_level(const std::vector<uint64_t>& level_bytes, uint64_t most) {
  int k = 0;
  if (!level_bytes.empty() && level_bytes[0] > 4 * most)
    while (k + 1 < int(level_bytes.size()) && level_bytes[size_t(k)] > most) ++k;
  return k;
}

Volume coarser_geometry(const Volume& fine) {
  Volume c;
  c.dims = level_dims(fine.dims, 1);
  for (int a = 0; a < 3; ++a) c.spacing[a] = fine.spacing[a] * double(fine.dims[a]) / double(c.dims[a]);
  c.unit = fine.unit;
  c.origin = fine.origin;
  c.type = fine.type;
  return c;
}

namespace {
// The distinct fine indices a coarse index c covers along an axis of n voxels: 2c and 2c + 1, or
// only 2c at an odd edge's end.
struct Span {
  int64_t first, count;
};
Span covered(int64_t c, int64_t n) { return {2 * c, std::min<int64_t>(2, n - 2 * c)}; }

template <class T>
void mean_slice(const Volume& fine, const std::array<int64_t, 3>& cd, int64_t z, T* out) {
  const auto* in = reinterpret_cast<const T*>(fine.voxels().data());
  const uint64_t nx = uint64_t(fine.dims[0]), ny = uint64_t(fine.dims[1]);
  const Span sz = covered(z, fine.dims[2]);
  for (int64_t y = 0; y < cd[1]; ++y) {
    const Span sy = covered(y, fine.dims[1]);
    for (int64_t x = 0; x < cd[0]; ++x) {
      const Span sx = covered(x, fine.dims[0]);
      double sum = 0;
      for (int64_t k = sz.first; k < sz.first + sz.count; ++k)
        for (int64_t j = sy.first; j < sy.first + sy.count; ++j)
          for (int64_t i = sx.first; i < sx.first + sx.count; ++i)
            sum += double(in[(uint64_t(k) * ny + uint64_t(j)) * nx + uint64_t(i)]);
      const double mean = sum / double(sz.count * sy.count * sx.count);
      out[uint64_t(y) * uint64_t(cd[0]) + uint64_t(x)] = std::is_floating_point_v<T> ? T(mean) : T(std::floor(mean + 0.5));
    }
  }
}
}  // namespace

void downsample_slice(const Volume& fine, int64_t z, std::byte* out) {
  const auto cd = level_dims(fine.dims, 1);
  switch (fine.type) {
    case VoxelType::U8: mean_slice(fine, cd, z, reinterpret_cast<uint8_t*>(out)); break;
    case VoxelType::U16: mean_slice(fine, cd, z, reinterpret_cast<uint16_t*>(out)); break;
    case VoxelType::F32: mean_slice(fine, cd, z, reinterpret_cast<float*>(out)); break;
  }
  // The fine slices are done with.
  const uint64_t slice = uint64_t(fine.dims[0]) * uint64_t(fine.dims[1]);
  const Span sz = covered(z, fine.dims[2]);
  fine.release_voxels(uint64_t(sz.first) * slice, uint64_t(sz.count) * slice);
}

Volume downsample(const Volume& fine) {
  Volume c = coarser_geometry(fine);
  const uint64_t slice = uint64_t(c.dims[0]) * uint64_t(c.dims[1]) * voxel_type_size(c.type);
  c.data.resize(slice * uint64_t(c.dims[2]));
  for (int64_t z = 0; z < c.dims[2]; ++z) downsample_slice(fine, z, c.data.data() + uint64_t(z) * slice);
  return c;
}

}  // namespace interfero::scene
