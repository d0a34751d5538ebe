#include <interfero/app/medium.hpp>

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <vector>

namespace interfero::app {

using namespace interfero::scene;  // (the engine's scene types: Volume, Camera, TransferFunction, ...)

MediumEstimate estimate_medium(const Volume& v, const VolumeStats& stats) {
  MediumEstimate m;
  const int64_t nx = v.dims[0], ny = v.dims[1], nz = v.dims[2];
  if (nx < 1 || ny < 1 || nz < 1) return m;
  // The six faces, strided so a large volume costs at most ~1e6 reads.
  const uint64_t face = uint64_t(nx * ny + ny * nz + nx * nz) * 2;
  const int64_t stride = std::max<int64_t>(1, int64_t(std::sqrt(double(face) / 1e6)));
  std::vector<double> border;
  auto at = [&](int64_t x, int64_t y, int64_t z) { border.push_back(v.value(uint64_t((z * ny + y) * nx + x))); };
  // A split render's process samples the faces' part in its own slices, on the same stride grid,
  // and every process sorts the gathered whole: the same percentiles as one process.
  const int64_t z0 = v.share ? v.share->z0 : 0, z1 = v.share ? v.share->z1 : nz;
  const int64_t zs = (z0 + stride - 1) / stride * stride;  // the first slice on the stride grid
  // Slice by slice, each let go once sampled: a mapped volume's strided x faces touch a page in
  // every row they visit (measured: 1.06 GB resident for a 2 GiB file when they went at the end).
  const uint64_t slice = uint64_t(nx) * uint64_t(ny);
  for (int64_t z : {int64_t(0), nz - 1})
    if (z >= z0 && z < z1) {
      for (int64_t y = 0; y < ny; y += stride)
        for (int64_t x = 0; x < nx; x += stride) at(x, y, z);
      v.release_voxels(uint64_t(z) * slice, slice);
    }
  for (int64_t z = zs; z < z1; z += stride) {
    for (int64_t y : {int64_t(0), ny - 1})
      for (int64_t x = 0; x < nx; x += stride) at(x, y, z);
    for (int64_t x : {int64_t(0), nx - 1})
      for (int64_t y = 0; y < ny; y += stride) at(x, y, z);
    v.release_voxels(uint64_t(z) * slice, slice);
  }
  if (v.share) border = v.share->processes->gather(border);
  if (border.empty()) return m;
  // The level: past the border's 99th percentile by half its distance from the median. A medium's
  // noise is not Gaussian (the bundled 160^3 cell's border: half its voxels 0-3, the rest spread to
  // 2.6 % of the range, P99 1606, max 1638: level 2407), and a cell of the occupancy grid (~1000
  // voxels) is empty for the OPD only if all its voxels lie at or below the level; a specimen
  // touching the border in under 1 % of its voxels moves it little (the 64^3 cell, whose outer
  // shell reaches the border: P99 2769, level 4127, 6.7 % of the range).
  std::sort(border.begin(), border.end());
  auto q = [&](double f) { return border[std::min(border.size() - 1, size_t(f * double(border.size())))]; };
  m.median = q(0.5);
  m.noise = 0.5 * (q(0.8413) - q(0.1587));
  m.level = q(0.99) + 0.5 * (q(0.99) - m.median);
  // The specimen must keep most of what lies above the medium's typical value: the level in the lower
  // half from the border's median to the data's maximum (not from the data's minimum: a cryo-EM map's
  // zero-mean noise reaches as far below the medium as above it, and would push the level past the
  // range's middle).
  m.usable = std::isfinite(m.level) && stats.max > stats.min && m.level < m.median + 0.5 * (stats.max - m.median);
  return m;
}

std::string MediumEstimate::describe() const {
  return fmt::format("the medium (the volume's border): median {:.6g}, spread {:.3g}; f = 0 at and below {:.6g}", median,
                     noise, level);
}

}  // namespace interfero::app
