#include <interfero/app/framing.hpp>

#include <algorithm>

namespace interfero::app {

std::optional<Occupied> occupied_extent(const render::Renderer::OccupiedCells& cells) {
  const auto& n = cells.cells;
  const auto& dims = cells.dims;
  const auto& sp = cells.spacing;
  const auto& occupied = cells.occupied;
  auto inside = [&](int64_t i, int64_t j, int64_t k) { return i >= 0 && j >= 0 && k >= 0 && i < n[0] && j < n[1] && k < n[2]; };
  auto idx = [&](int64_t i, int64_t j, int64_t k) { return size_t((k * n[1] + j) * n[0] + i); };
  auto at = [&](const std::vector<uint8_t>& set, int64_t i, int64_t j, int64_t k) {
    return inside(i, j, k) && set[idx(i, j, k)] != 0;
  };
  // A cell's corner in world units (the last cell ends at the volume's face).
  auto corner = [&](const std::array<int64_t, 3>& c) {
    glm::dvec3 p;
    for (int a = 0; a < 3; ++a) p[a] = double(std::min(c[a] * cells.cell_voxels, dims[a])) * sp[a];
    return p;
  };
  // The specimen, not the medium's noise. A noise spike above the medium's level occupies the cells
  // around it; Gaussian noise with the level at 3.5 sigma occupies about a fifth of the medium's cells
  // (a cell's footprint is ~1000 voxels), too many for connected groups to tell apart. So a cell frames
  // only when at least 9 of its 26 neighbours are occupied too (a cell on a flat surface of the
  // specimen has 17; a random fifth gives 9 or more to about 5 %), and connected groups of those
  // (26 neighbours) smaller than 1 % of the largest, or than 4 cells, are left out. Left out of the
  // framing only: they still render.
  std::vector<uint8_t> dense(occupied.size(), 0);
  for (int64_t k = 0; k < n[2]; ++k)
    for (int64_t j = 0; j < n[1]; ++j)
      for (int64_t i = 0; i < n[0]; ++i) {
        if (!occupied[idx(i, j, k)]) continue;
        int around = 0;
        for (int dk = -1; dk <= 1; ++dk)
          for (int dj = -1; dj <= 1; ++dj)
            for (int di = -1; di <= 1; ++di) around += (di || dj || dk) && at(occupied, i + di, j + dj, k + dk);
        dense[idx(i, j, k)] = around >= 9;
      }
  std::vector<int32_t> group(occupied.size(), -1);
  std::vector<size_t> sizes;
  std::vector<size_t> stack;
  for (size_t c0 = 0; c0 < occupied.size(); ++c0) {
    if (!dense[c0] || group[c0] >= 0) continue;
    const int32_t id = int32_t(sizes.size());
    size_t size = 0;
    group[c0] = id;
    stack.assign(1, c0);
    while (!stack.empty()) {
      const size_t c = stack.back();
      stack.pop_back();
      ++size;
      const int64_t i = int64_t(c % size_t(n[0])), j = int64_t(c / size_t(n[0]) % size_t(n[1])),
                    k = int64_t(c / size_t(n[0] * n[1]));
      for (int dk = -1; dk <= 1; ++dk)
        for (int dj = -1; dj <= 1; ++dj)
          for (int di = -1; di <= 1; ++di) {
            if (!at(dense, i + di, j + dj, k + dk)) continue;
            const size_t q = idx(i + di, j + dj, k + dk);
            if (group[q] < 0) group[q] = id, stack.push_back(q);
          }
    }
    sizes.push_back(size);
  }
  const size_t largest = sizes.empty() ? 0 : *std::max_element(sizes.begin(), sizes.end());
  const size_t keep_at = std::max<size_t>(std::min<size_t>(4, largest), (largest + 99) / 100);
  auto kept = [&](int64_t i, int64_t j, int64_t k) {
    return at(dense, i, j, k) && sizes[size_t(group[idx(i, j, k)])] >= keep_at;
  };
  Occupied o;
  std::array<int64_t, 3> lo{n[0], n[1], n[2]}, hi{-1, -1, -1};
  for (int64_t k = 0; k < n[2]; ++k)
    for (int64_t j = 0; j < n[1]; ++j)
      for (int64_t i = 0; i < n[0]; ++i) {
        if (!occupied[idx(i, j, k)]) continue;
        if (!kept(i, j, k)) {
          ++o.left_out;
          continue;
        }
        const std::array<int64_t, 3> c{i, j, k};
        for (int a = 0; a < 3; ++a) lo[a] = std::min(lo[a], c[a]), hi[a] = std::max(hi[a], c[a]);
        // Only cells with a face neighbour left out can hold a point of the kept cells' hull.
        if (kept(i - 1, j, k) && kept(i + 1, j, k) && kept(i, j - 1, k) && kept(i, j + 1, k) && kept(i, j, k - 1) &&
            kept(i, j, k + 1))
          continue;
        for (int q = 0; q < 8; ++q) o.corners.push_back(corner({i + (q & 1), j + ((q >> 1) & 1), k + ((q >> 2) & 1)}));
      }
  if (hi[0] < 0) return std::nullopt;
  o.lo = corner(lo);
  o.hi = corner({hi[0] + 1, hi[1] + 1, hi[2] + 1});
  return o;
}

}  // namespace interfero::app
