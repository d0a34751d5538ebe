#include <interfero/scene/volume.hpp>

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

namespace interfero::scene {

const char* voxel_type_name(VoxelType t) {
  switch (t) {
    case VoxelType::U8: return "uint8";
    case VoxelType::U16: return "uint16";
    case VoxelType::F32: return "float32";
  }
  return "?";
}

size_t voxel_type_size(VoxelType t) {
  switch (t) {
    case VoxelType::U8: return 1;
    case VoxelType::U16: return 2;
    case VoxelType::F32: return 4;
  }
  return 0;
}

double Volume::value(uint64_t i) const {
  switch (type) {
    case VoxelType::U8: return double(std::to_integer<uint8_t>(voxels()[i]));
    case VoxelType::U16: {
      uint16_t v;
      std::memcpy(&v, voxels().data() + 2 * i, 2);
      return v;
    }
    case VoxelType::F32: {
      float v;
      std::memcpy(&v, voxels().data() + 4 * i, 4);
      return v;
    }
  }
  return 0;
}

std::vector<uint64_t> value_histogram(const Volume& v, const VolumeStats& s, int bins, uint64_t max_samples) {
  IFO_CHECK(bins > 0 && max_samples > 0, "value_histogram: {} bins, {} samples", bins, max_samples);
  std::vector<uint64_t> h(size_t(bins), 0);
  const uint64_t n = v.voxel_count();
  const uint64_t stride = std::max<uint64_t>(1, (n + max_samples - 1) / max_samples);
  const double range = s.max - s.min;
  const double scale = range > 0 ? bins / range : 0.0;
  Volume::Releaser behind(v);  // (a mapped volume's pages behind the walk go)
  for (uint64_t i = 0; i < n; i += stride) {
    const double x = v.value(i);
    behind.upto(i);
    if (!std::isfinite(x)) continue;
    const double b = (x - s.min) * scale;
    h[size_t(std::clamp(b, 0.0, double(bins - 1)))] += 1;
  }
  behind.upto(n);
  return h;
}

double Volume::min_spacing() const { return std::min({spacing[0], spacing[1], spacing[2]}); }

Volume make_volume(std::array<int64_t, 3> dims, VoxelType type) {
  Volume v;
  v.dims = dims;
  v.type = type;
  v.data.resize(v.voxel_count() * voxel_type_size(type));
  return v;
}

namespace {
// `behind(e)`: voxels before e are done with.
// The sums a range of voxels contributes: what ranks of a split render reduce.
struct PartialStats {
  double lo = 0, hi = 0, sum = 0, sum2 = 0;
  uint64_t finite = 0, nonfinite = 0;
};

template <class T, class Behind>
PartialStats stats_of(const T* p, uint64_t n, Behind behind) {
  PartialStats s;
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  // Two-level sums keep the mean and variance accurate for billions of voxels. Within a block, 8
  // independent lanes let the compiler vectorise (one pass at about memory speed); a block holding
  // a NaN or Inf takes the per-voxel path.
  double sum = 0, sum2 = 0;
  uint64_t finite = 0;
  constexpr uint64_t kBlock = 1u << 16;
  constexpr int kLanes = 8;
  for (uint64_t b = 0; b < n; b += kBlock) {
    const uint64_t e = std::min(n, b + kBlock);
    bool clean = true;
    if constexpr (std::is_floating_point_v<T>) {
      int bad = 0;
      for (uint64_t i = b; i < e; ++i) bad |= !(std::abs(p[i]) <= std::numeric_limits<T>::max());
      clean = bad == 0;
    }
    double bs = 0, bs2 = 0;
    if (clean) {
      double l[kLanes], h[kLanes], s1[kLanes] = {}, s2[kLanes] = {};
      for (int j = 0; j < kLanes; ++j) l[j] = lo, h[j] = hi;
      uint64_t i = b;
      for (; i + kLanes <= e; i += kLanes)
        for (int j = 0; j < kLanes; ++j) {
          const double v = double(p[i + uint64_t(j)]);
          l[j] = std::min(l[j], v);
          h[j] = std::max(h[j], v);
          s1[j] += v;
          s2[j] += v * v;
        }
      for (; i < e; ++i) {
        const double v = double(p[i]);
        l[0] = std::min(l[0], v);
        h[0] = std::max(h[0], v);
        s1[0] += v;
        s2[0] += v * v;
      }
      for (int j = 0; j < kLanes; ++j) {
        lo = std::min(lo, l[j]);
        hi = std::max(hi, h[j]);
        bs += s1[j];
        bs2 += s2[j];
      }
      finite += e - b;
    } else {
      for (uint64_t i = b; i < e; ++i) {
        const double v = double(p[i]);
        if (!std::isfinite(v)) {
          ++s.nonfinite;
          continue;
        }
        lo = std::min(lo, v);
        hi = std::max(hi, v);
        bs += v;
        bs2 += v * v;
        ++finite;
      }
    }
    sum += bs;
    sum2 += bs2;
    behind(e);
  }
  s.lo = lo;
  s.hi = hi;
  s.sum = sum;
  s.sum2 = sum2;
  s.finite = finite;
  return s;
}
}  // namespace

VolumeStats compute_stats(const Volume& v) {
  // A split render's process reads only its own slices and reduces (core/collective.hpp).
  // (not a structured binding: clang 14, the fuzz preset's, cannot capture one)
  const std::pair<uint64_t, uint64_t> owned = v.owned_voxels();
  const uint64_t first = owned.first, n = owned.second;
  Volume::Releaser releaser(v, first);  // (a mapped volume's pages go behind the pass)
  auto behind = [&](uint64_t e) { releaser.upto(first + e); };
  PartialStats p;
  const std::byte* base = v.voxels().data() + first * voxel_type_size(v.type);
  switch (v.type) {
    case VoxelType::U8: p = stats_of(reinterpret_cast<const uint8_t*>(base), n, behind); break;
    case VoxelType::U16: p = stats_of(reinterpret_cast<const uint16_t*>(base), n, behind); break;
    case VoxelType::F32: p = stats_of(reinterpret_cast<const float*>(base), n, behind); break;
  }
  if (v.share) {
    const Collective& c = *v.share->processes;
    double lo[1] = {p.lo}, hi[1] = {p.hi}, sums[2] = {p.sum, p.sum2};
    uint64_t counts[2] = {p.finite, p.nonfinite};
    c.min(lo);
    c.max(hi);
    c.sum(sums);
    c.sum(counts);
    p = {lo[0], hi[0], sums[0], sums[1], counts[0], counts[1]};
  }
  VolumeStats s;
  s.nonfinite = p.nonfinite;
  if (p.finite > 0) {
    s.min = p.lo;
    s.max = p.hi;
    s.mean = p.sum / double(p.finite);
    s.std = std::sqrt(std::max(0.0, p.sum2 / double(p.finite) - s.mean * s.mean));
  }
  return s;
}

Status check_spacing(const Volume& v, const std::string& what) {
  for (int a = 0; a < 3; ++a) {
    const double sp = v.spacing[a];
    if (!(sp > 0) || !std::isfinite(sp))
      return input_error(fmt::format("{}: spacing along {} is {}, it must be a positive finite length", what, "xyz"[a], sp));
    if (sp < kMinSpacing || sp > kMaxSpacing)
      return input_error(fmt::format("{}: spacing along {} is {} {}, outside {:g} to {:g} {} (a render's float arithmetic "
                                     "would overflow or underflow)",
                                     what, "xyz"[a], sp, v.unit, kMinSpacing, kMaxSpacing, v.unit));
  }
  return Ok{};
}

Result<VolumeStats> sanitize_volume(Volume& v, NonFinitePolicy policy, const std::string& what) {
  if (v.dims[0] <= 0 || v.dims[1] <= 0 || v.dims[2] <= 0)
    return input_error(fmt::format("{}: the volume is empty ({}x{}x{} voxels)", what, v.dims[0], v.dims[1], v.dims[2]));
  const uint64_t held = v.mapped ? v.mapped->bytes().size() - std::min(v.mapped->bytes().size(), v.mapped_offset) : v.data.size();
  if (v.mapped ? held < v.voxel_count() * voxel_type_size(v.type) : held != v.voxel_count() * voxel_type_size(v.type))
    return input_error(fmt::format("{}: holds {} bytes of data, {}x{}x{} {} needs {}", what, held, v.dims[0],
                                   v.dims[1], v.dims[2], voxel_type_name(v.type),
                                   v.voxel_count() * voxel_type_size(v.type)));
  for (int a = 0; a < 3; ++a)
    if (!(v.spacing[a] > 0) || !std::isfinite(v.spacing[a]))
      return input_error(fmt::format("{}: spacing along {} is {}, it must be a positive finite length", what,
                                     "xyz"[a], v.spacing[a]));
  VolumeStats s = compute_stats(v);
  if (s.nonfinite > 0) {
    if (policy == NonFinitePolicy::Error)
      return input_error(fmt::format("{}: {} of {} voxels are NaN or infinite (use --nonfinite zero to replace them by 0)",
                                     what, s.nonfinite, v.voxel_count()));
    if (v.mapped) {
      // (a mapped file is never written: the repaired volume is a copy in memory)
      v.data.assign(v.voxels().begin(), v.voxels().end());
      v.mapped.reset();
    }
    auto* p = reinterpret_cast<float*>(v.data.data());
    for (uint64_t i = 0; i < v.voxel_count(); ++i)
      if (!std::isfinite(p[i])) p[i] = 0.0f;
    spdlog::warn("{}: replaced {} NaN or infinite voxels by 0", what, s.nonfinite);
    s = compute_stats(v);
  }
  if (s.min == s.max)
    spdlog::warn("{}: the volume is constant ({}); its normalised value is 0 everywhere", what, s.min);
  return s;
}

}  // namespace interfero::scene
