#include <interfero/render/cast_plan.hpp>

#include <algorithm>
#include <cstring>

namespace interfero::render {

std::array<int, 4> intersect_rects(const std::array<int, 4>& a, const std::array<int, 4>& b) {
  std::array<int, 4> r = {std::max(a[0], b[0]), std::max(a[1], b[1]), std::min(a[2], b[2]), std::min(a[3], b[3])};
  if (r[2] < r[0]) r[2] = r[0];
  if (r[3] < r[1]) r[3] = r[1];
  return r;
}

CastPlan merge_casts(const std::vector<CastRequest>& requests) {
  CastPlan plan;
  for (const auto& c : requests) {
    auto [it, fresh] = plan.casts.try_emplace(c.key);
    CastRequest& rc = it->second;
    if (fresh) {
      rc = c;
      rc.channels.clear();
      rc.names.clear();
    }
    for (size_t i = 0; i < c.channels.size(); ++i)
      if (std::find(rc.names.begin(), rc.names.end(), c.names[i]) == rc.names.end()) {
        rc.channels.push_back(c.channels[i]);
        rc.names.push_back(c.names[i]);
      }
  }
  // A channel that depends on neither the region nor the shear (no twin) has the same value at a
  // pixel whoever asks: when the full image's cast computes it, the other casts take it from there.
  auto full = plan.casts.find("ray.full");
  if (full == plan.casts.end()) return plan;
  std::map<uint64_t, std::string> shared;
  for (size_t i = 0; i < full->second.channels.size(); ++i) shared[full->second.channels[i].key()] = full->second.names[i];
  for (auto& [key, rc] : plan.casts) {
    if (key == "ray.full") continue;
    for (size_t i = 0; i < rc.channels.size();) {
      auto it = shared.find(rc.channels[i].key());
      if (it != shared.end() && !rc.channels[i].twin()) {
        plan.alias[rc.names[i]] = it->second;
        rc.channels.erase(rc.channels.begin() + std::ptrdiff_t(i));
        rc.names.erase(rc.names.begin() + std::ptrdiff_t(i));
      } else {
        ++i;
      }
    }
  }
  std::erase_if(plan.casts, [](const auto& kv) { return kv.second.channels.empty(); });
  return plan;
}

bool same_map(const std::vector<IfoMapPoint>& a, const std::vector<IfoMapPoint>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(IfoMapPoint)) == 0;
}

EmptyMaps assign_empty_maps(const std::map<std::string, CastRequest>& casts) {
  EmptyMaps e;
  auto bit_of = [&](const ChannelSpec& c) -> int {
    if (c.never_empty) return -1;
    for (size_t k = 0; k < e.maps.size(); ++k)
      if (same_map(e.maps[k], c.empty_map)) return int(k);
    if (e.maps.size() == 8) return -1;  // one byte a cell
    e.maps.push_back(c.empty_map);
    return int(e.maps.size() - 1);
  };
  for (const auto& [key, rc] : casts) {
    int mask = 0;
    for (const auto& c : rc.channels) {
      const int bit = bit_of(c);
      if (bit < 0) {
        mask = -1;
        break;
      }
      mask |= 1 << bit;
    }
    e.mask[key] = mask;
  }
  return e;
}

std::vector<BrickDispatch> brick_sweep(const scene::BrickLayout& L, double sp, int64_t slot_length,
                                       const std::array<glm::dvec3, 3>& dirs, const std::array<int, 4>& rect,
                                       const std::array<int, 4>& region, const glm::dvec3& box_hi,
                                       const std::function<std::array<int, 4>(const glm::dvec3&, const glm::dvec3&)>& project) {
  const int a = L.axis;
  // The sign of the rays' direction along the cut axis at the rectangle's corners (it is affine in
  // the pixel before normalisation, so the corners bound it).
  double dmin = 1e300, dmax = -1e300;
  for (int c = 0; c < 4; ++c) {
    const double x = (c & 1) ? rect[2] - 0.5 : rect[0] + 0.5, y = (c & 2) ? rect[3] - 0.5 : rect[1] + 0.5;
    const glm::dvec3 d = dirs[0] + x * dirs[1] + y * dirs[2];
    dmin = std::min(dmin, d[a] / glm::length(d));
    dmax = std::max(dmax, d[a] / glm::length(d));
  }
  const double eps = 1e-6;
  std::vector<int> sweeps;
  if (dmin > eps) sweeps = {1};
  else if (dmax < -eps) sweeps = {-1};
  else if (dmin >= -eps && dmax <= eps) sweeps = {0};  // rays along the cuts: each stays in one brick
  else sweeps = {1, -1};
  std::vector<BrickDispatch> out;
  const size_t n = L.pieces();
  for (int sw : sweeps)
    for (size_t i = 0; i < n; ++i) {
      const size_t k = sw < 0 ? n - 1 - i : i;
      BrickDispatch bd;
      bd.brick = k;
      bd.last = i + 1 == n;
      bd.sweep = sweeps.size() == 1 ? 0 : sw;
      glm::dvec3 lo(0.0), hi = box_hi;
      lo[a] = double(L.cuts[k]) * sp;
      hi[a] = double(L.cuts[k + 1]) * sp;
      bd.owned_lo = k == 0 ? -3.0e38f : float(lo[a]);
      bd.owned_hi = k + 1 == n ? 3.0e38f : float(hi[a]);
      bd.tex_lo = float(double(L.texture_lo(k)) * sp);
      bd.tex_inv_len = float(1.0 / (double(slot_length) * sp));
      bd.rect = bd.last ? region : intersect_rects(rect, project(lo, hi));
      out.push_back(bd);
    }
  return out;
}

}  // namespace interfero::render
