#include <interfero/render/occupancy.hpp>

#include <algorithm>
#include <cmath>
#include <functional>

namespace interfero::render {

namespace {

// Along one axis, the cells whose footprint holds voxel i: its own, and a neighbour when i lies on a
// face (the neighbour's samples near that face read it).
int cells_of(int64_t i, int64_t n_cells, int64_t out[2]) {
  const int64_t c = i / ValueRangeGrid::kCell, r = i % ValueRangeGrid::kCell;
  int k = 0;
  out[k++] = c;
  if (r == 0 && c > 0) out[k++] = c - 1;
  if (r == ValueRangeGrid::kCell - 1 && c + 1 < n_cells) out[k++] = c + 1;
  return k;
}

// Per cell, the min and max of the footprint's values in their own type, then to_t of each: exact
// for any to_t that does not decrease (a conversion to texels and the normalisation after it).
// `behind(z)`: slices before z are done with. Only slices [za, zb) are read: a cell whose footprint
// lies partly outside gets the range of its part (a split render's processes merge theirs).
template <class T, class ToT, class Behind>
ValueRangeGrid value_ranges(std::span<const T> texels, const std::array<int64_t, 3>& d, ToT to_t, Behind behind,
                            int64_t za, int64_t zb) {
  constexpr int64_t C = ValueRangeGrid::kCell;
  ValueRangeGrid g;
  for (int a = 0; a < 3; ++a) g.cells[a] = (d[a] + C - 1) / C;
  const size_t n = size_t(g.cells[0] * g.cells[1] * g.cells[2]);
  std::vector<T> lo(n, std::numeric_limits<T>::max()), hi(n, std::numeric_limits<T>::lowest());
  std::vector<T> row_lo(size_t(g.cells[0])), row_hi(size_t(g.cells[0]));
  for (int64_t z = za; z < zb; behind(++z))
    for (int64_t y = 0; y < d[1]; ++y) {
      const T* row = texels.data() + (uint64_t(z) * uint64_t(d[1]) + uint64_t(y)) * uint64_t(d[0]);
      // The row's footprint range for each cell along x: voxels [16c - 1, 16c + 16].
      for (int64_t cx = 0; cx < g.cells[0]; ++cx) {
        const int64_t a = std::max<int64_t>(0, cx * C - 1), b = std::min(d[0], cx * C + C + 1);
        T l = row[a], h = row[a];
        for (int64_t x = a + 1; x < b; ++x) {
          l = std::min(l, row[x]);
          h = std::max(h, row[x]);
        }
        row_lo[size_t(cx)] = l;
        row_hi[size_t(cx)] = h;
      }
      int64_t cy[2], cz[2];
      const int ny = cells_of(y, g.cells[1], cy), nz = cells_of(z, g.cells[2], cz);
      for (int iz = 0; iz < nz; ++iz)
        for (int iy = 0; iy < ny; ++iy) {
          const size_t base = size_t((cz[iz] * g.cells[1] + cy[iy]) * g.cells[0]);
          for (int64_t cx = 0; cx < g.cells[0]; ++cx) {
            lo[base + size_t(cx)] = std::min(lo[base + size_t(cx)], row_lo[size_t(cx)]);
            hi[base + size_t(cx)] = std::max(hi[base + size_t(cx)], row_hi[size_t(cx)]);
          }
        }
    }
  g.lo.resize(n);
  g.hi.resize(n);
  for (size_t i = 0; i < n; ++i) {
    g.lo[i] = to_t(double(lo[i]));
    g.hi[i] = to_t(double(hi[i]));
  }
  return g;
}

auto affine(double scale, double offset) {
  return [=](double v) { return float(std::clamp(v * scale + offset, 0.0, 1.0)); };
}

// max |value(t)| over [a, b] of a piecewise-linear function given by (t, value) points, constant
// beyond its ends: the maximum sits at an end of the interval or at a point inside it.
template <class Points, class Value>
double max_abs_over(const Points& pts, double a, double b, Value value) {
  auto at = [&](double t) {
    if (t <= pts.front().t) return value(pts.front());
    if (t >= pts.back().t) return value(pts.back());
    for (size_t i = 0; i + 1 < pts.size(); ++i)
      if (t <= pts[i + 1].t) {
        const double dt = pts[i + 1].t - pts[i].t;
        const double w = dt > 0 ? (t - pts[i].t) / dt : 1.0;
        return value(pts[i]) + w * (value(pts[i + 1]) - value(pts[i]));
      }
    return value(pts.back());
  };
  double m = std::max(std::abs(at(a)), std::abs(at(b)));
  for (const auto& p : pts)
    if (p.t > a && p.t < b) m = std::max(m, std::abs(value(p)));
  return m;
}

}  // namespace

ValueRangeGrid value_ranges_u16(std::span<const uint16_t> t, const std::array<int64_t, 3>& d, double scale,
                                double offset) {
  return value_ranges(t, d, affine(scale, offset), [](int64_t) {}, 0, d[2]);
}

ValueRangeGrid value_ranges_f32(std::span<const float> t, const std::array<int64_t, 3>& d, double scale,
                                double offset) {
  return value_ranges(t, d, affine(scale, offset), [](int64_t) {}, 0, d[2]);
}

ValueRangeGrid value_ranges_voxels(const scene::Volume& v, const std::function<float(double)>& to_t) {
  const uint64_t n = v.voxel_count();
  const uint64_t slice = uint64_t(v.dims[0]) * uint64_t(v.dims[1]);
  // A split render's process: its own slices and the one either side (its cells' footprints), then
  // every cell's range merged over the processes (each cell's whole footprint is one process's).
  const int64_t za = v.share ? std::max<int64_t>(0, v.share->z0 - 1) : 0;
  const int64_t zb = v.share ? std::min(v.dims[2], v.share->z1 + 1) : v.dims[2];
  scene::Volume::Releaser releaser(v, uint64_t(za) * slice);  // (a mapped volume's slices behind the pass go)
  auto behind = [&](int64_t z) { releaser.upto(uint64_t(z) * slice); };
  ValueRangeGrid g;
  switch (v.type) {
    case scene::VoxelType::U8: g = value_ranges(std::span(reinterpret_cast<const uint8_t*>(v.voxels().data()), n), v.dims, to_t, behind, za, zb); break;
    case scene::VoxelType::U16: g = value_ranges(std::span(reinterpret_cast<const uint16_t*>(v.voxels().data()), n), v.dims, to_t, behind, za, zb); break;
    case scene::VoxelType::F32: g = value_ranges(std::span(reinterpret_cast<const float*>(v.voxels().data()), n), v.dims, to_t, behind, za, zb); break;
  }
  v.release_voxels(uint64_t(za) * slice, uint64_t(zb - za) * slice);
  if (v.share) {
    std::vector<double> lo(g.lo.begin(), g.lo.end()), hi(g.hi.begin(), g.hi.end());
    v.share->processes->min(lo);
    v.share->processes->max(hi);
    for (size_t i = 0; i < lo.size(); ++i) {
      g.lo[i] = float(lo[i]);
      g.hi[i] = float(hi[i]);
    }
  }
  return g;
}

std::vector<uint8_t> classify_cells(const ValueRangeGrid& g, const std::vector<std::vector<IfoMapPoint>>& maps) {
  struct Pt {
    double t, y;
  };
  std::vector<std::vector<Pt>> pts;
  for (const auto& m : maps) {
    auto& v = pts.emplace_back();
    for (const auto& p : m) v.push_back({double(p.v), double(p.y)});
  }
  std::vector<uint8_t> occ(g.count());
  for (size_t i = 0; i < occ.size(); ++i) {
    const double a = double(g.lo[i]) - 1e-6, b = double(g.hi[i]) + 1e-6;
    uint8_t o = 0;
    for (size_t k = 0; k < pts.size() && k < 8; ++k)
      if (max_abs_over(pts[k], a, b, [](const Pt& p) { return p.y; }) > 0) o |= uint8_t(1u << k);
    occ[i] = o;
  }
  return occ;
}

std::vector<uint8_t> empty_distance(std::span<const uint8_t> occ, const std::array<int64_t, 3>& cells, uint8_t mask) {
  const int64_t nx = cells[0], ny = cells[1], nz = cells[2];
  std::vector<uint8_t> d(occ.size());
  if (int64_t(occ.size()) != nx * ny * nz) return d;  // (all 0: every cell occupied, nothing skipped)
  for (size_t i = 0; i < occ.size(); ++i) d[i] = (occ[i] & mask) ? 0 : 255;
  // Two raster passes over the 26 neighbours with unit steps (Rosenfeld and Pfaltz's sequential
  // transform), which is exact for the chessboard metric: forward with the 13 neighbours visited
  // before a cell, backward with the 13 after it.
  auto pass = [&](int sign) {
    for (int64_t zz = 0; zz < nz; ++zz)
      for (int64_t yy = 0; yy < ny; ++yy)
        for (int64_t xx = 0; xx < nx; ++xx) {
          const int64_t x = sign > 0 ? xx : nx - 1 - xx, y = sign > 0 ? yy : ny - 1 - yy, z = sign > 0 ? zz : nz - 1 - zz;
          uint8_t& here = d[size_t(x + nx * (y + ny * z))];
          if (here == 0) continue;
          int best = here;
          for (int dz = -1; dz <= 0; ++dz)
            for (int dy = -1; dy <= 1; ++dy)
              for (int dx = -1; dx <= 1; ++dx) {
                if (dz == 0 && (dy > 0 || (dy == 0 && dx >= 0))) continue;  // not visited yet (or itself)
                const int64_t qx = x + sign * dx, qy = y + sign * dy, qz = z + sign * dz;
                if (qx < 0 || qy < 0 || qz < 0 || qx >= nx || qy >= ny || qz >= nz) continue;
                best = std::min(best, int(d[size_t(qx + nx * (qy + ny * qz))]) + 1);
              }
          here = uint8_t(std::min(best, 255));
        }
  };
  pass(+1);
  pass(-1);
  return d;
}

}  // namespace interfero::render
