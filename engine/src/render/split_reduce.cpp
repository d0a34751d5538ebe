#include <interfero/render/split_reduce.hpp>

#include <interfero/core/error.hpp>

#include <algorithm>

namespace interfero::render {

namespace {
size_t doubles_of(const PartialChannel& c) {
  if (c.combine == IFO_COMBINE_SUM && c.compensated) return 1;
  if (c.combine == IFO_COMBINE_OVER) return 4;
  return c.state_size;
}
}  // namespace

size_t partial_record_size(const std::vector<PartialChannel>& channels) {
  size_t n = 1;
  for (const auto& c : channels) n += doubles_of(c);
  return n;
}

void combine_partial_records(const std::vector<PartialChannel>& channels, float termination_alpha, const double* lower,
                             double* higher, size_t n) {
  const size_t rec = partial_record_size(channels);
  for (size_t i = 0; i < n; ++i) {
    const double* lo = lower + i * rec;
    double* hi = higher + i * rec;
    // Increasing z: the lower ranks' slabs come first along the ray.
    const bool lower_first = lo[0] >= 0;
    size_t o = 1;
    for (const auto& c : channels) {
      const size_t k = doubles_of(c);
      switch (c.combine) {
        case IFO_COMBINE_SUM:
          for (size_t j = 0; j < k; ++j) hi[o + j] += lo[o + j];
          break;
        case IFO_COMBINE_MAX:
          for (size_t j = 0; j < k; ++j) hi[o + j] = std::max(hi[o + j], lo[o + j]);
          break;
        case IFO_COMBINE_MIN:
          for (size_t j = 0; j < k; ++j) hi[o + j] = std::min(hi[o + j], lo[o + j]);
          break;
        case IFO_COMBINE_OVER: {
          double front[4], back[4];
          for (size_t j = 0; j < 4; ++j) {
            front[j] = lower_first ? lo[o + j] : hi[o + j];
            back[j] = lower_first ? hi[o + j] : lo[o + j];
          }
          // (the comparison the ray loop makes, in float)
          const bool finished = float(front[3]) >= termination_alpha;
          for (size_t j = 0; j < 4; ++j) hi[o + j] = finished ? front[j] : front[j] + (1.0 - front[3]) * back[j];
          break;
        }
        default: IFO_CHECK(false, "combine operator {}", c.combine);
      }
      o += k;
    }
  }
}

uint64_t reduce_partial_states(const Collective& processes, std::vector<PartialChannel>& channels, int width,
                               const std::array<int, 4>& rect, const std::vector<int8_t>& dir, float termination_alpha) {
  const int w = rect[2] - rect[0], h = rect[3] - rect[1];
  if (w <= 0 || h <= 0) return 0;
  const size_t rec = partial_record_size(channels);
  const size_t n = size_t(w) * size_t(h);
  IFO_CHECK(dir.size() == n, "{} directions for {} pixels", dir.size(), n);
  std::vector<double> records(n * rec);
  auto texel = [&](const PartialChannel& c, int x, int y) {
    return c.texels->data() + (size_t(y) * size_t(width) + size_t(x)) * c.texel_floats;
  };
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      double* r = &records[(size_t(y) * size_t(w) + size_t(x)) * rec];
      r[0] = dir[size_t(y) * size_t(w) + size_t(x)];
      size_t o = 1;
      for (const auto& c : channels) {
        const float* t = texel(c, rect[0] + x, rect[1] + y);
        if (c.combine == IFO_COMBINE_SUM && c.compensated) r[o++] = double(t[0]) - double(t[1]);  // s - c
        else
          for (size_t j = 0; j < doubles_of(c); ++j) r[o++] = double(t[j]);
      }
    }
  const uint64_t sent = processes.reduce_ordered(
      records, rec, [&](const double* lo, double* hi, size_t k) { combine_partial_records(channels, termination_alpha, lo, hi, k); });
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const double* r = &records[(size_t(y) * size_t(w) + size_t(x)) * rec];
      size_t o = 1;
      for (auto& c : channels) {
        float* t = texel(c, rect[0] + x, rect[1] + y);
        if (c.combine == IFO_COMBINE_SUM && c.compensated) {
          // The state's two words again: s rounded, c what rounding left, negated (sum = s - c).
          const double v = r[o++];
          t[0] = float(v);
          t[1] = float(double(t[0]) - v);
        } else {
          for (size_t j = 0; j < doubles_of(c); ++j) t[j] = float(r[o++]);
        }
      }
    }
  return sent;
}

}  // namespace interfero::render
