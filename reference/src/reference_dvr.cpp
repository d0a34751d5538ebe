#include <interfero/reference/reference_dvr.hpp>

#include <algorithm>
#include <cmath>

namespace interfero::optics {

double sample_trilinear(const scene::Volume& v, double x, double y, double z) {
  const double p[3] = {x - 0.5, y - 0.5, z - 0.5};
  int64_t i0[3], i1[3];
  double w[3];
  for (int a = 0; a < 3; ++a) {
    const double f = std::floor(p[a]);
    w[a] = p[a] - f;
    i0[a] = std::clamp<int64_t>(int64_t(f), 0, v.dims[a] - 1);
    i1[a] = std::clamp<int64_t>(int64_t(f) + 1, 0, v.dims[a] - 1);
  }
  auto at = [&](int64_t ix, int64_t iy, int64_t iz) {
    return scene::stored_texel(v, uint64_t((iz * v.dims[1] + iy) * v.dims[0] + ix));
  };
  const double c00 = at(i0[0], i0[1], i0[2]) * (1 - w[0]) + at(i1[0], i0[1], i0[2]) * w[0];
  const double c10 = at(i0[0], i1[1], i0[2]) * (1 - w[0]) + at(i1[0], i1[1], i0[2]) * w[0];
  const double c01 = at(i0[0], i0[1], i1[2]) * (1 - w[0]) + at(i1[0], i0[1], i1[2]) * w[0];
  const double c11 = at(i0[0], i1[1], i1[2]) * (1 - w[0]) + at(i1[0], i1[1], i1[2]) * w[0];
  const double c0 = c00 * (1 - w[1]) + c10 * w[1];
  const double c1 = c01 * (1 - w[1]) + c11 * w[1];
  return c0 * (1 - w[2]) + c1 * w[2];
}

bool intersect_box(const glm::dvec3& o, const glm::dvec3& d, const std::array<double, 3>& extent, double& t0,
                   double& t1) {
  t0 = -3.0e38;
  t1 = 3.0e38;
  for (int a = 0; a < 3; ++a) {
    if (std::abs(d[a]) < 1e-12) {
      if (o[a] < 0 || o[a] > extent[a]) return false;
    } else {
      const double ta = (0 - o[a]) / d[a], tb = (extent[a] - o[a]) / d[a];
      t0 = std::max(t0, std::min(ta, tb));
      t1 = std::min(t1, std::max(ta, tb));
    }
  }
  t0 = std::max(t0, 0.0);
  return t1 > t0;
}


std::vector<double> reference_dvr(const scene::Volume& v, const scene::VolumeStats& stats,
                                  const scene::TransferFunction& tf, const ReferenceSettings& s) {
  const auto norm = scene::normalisation(v, stats);
  const auto extent = v.extent();
  const double min_sp = v.min_spacing();
  const double step = s.step_voxels * min_sp;
  const scene::RayBasis b = s.camera.ray_basis(s.width, s.height);
  std::vector<double> out(size_t(4) * s.width * s.height);
  for (int j = 0; j < s.height; ++j)
    for (int i = 0; i < s.width; ++i) {
      const double ci = i + 0.5, cj = j + 0.5;
      const glm::dvec3 o = b.o + ci * b.o_dx + cj * b.o_dy;
      const glm::dvec3 d = glm::normalize(b.d + ci * b.d_dx + cj * b.d_dy);
      double acc[4] = {0, 0, 0, 0};
      double t0, t1;
      if (intersect_box(o, d, extent, t0, t1) && (!s.slab || s.slab->clip(o, d, t0, t1))) {
        const double len = t1 - t0;
        const int64_t n_full = int64_t(std::floor(len / step));
        const double tail = len - double(n_full) * step;
        const glm::dvec3 entry = o + d * t0;
        auto segment = [&](double mid, double L) {
          const glm::dvec3 p = entry + d * mid;
          const double texel = sample_trilinear(v, p.x / v.spacing[0], p.y / v.spacing[1], p.z / v.spacing[2]);
          const double t = std::clamp(texel * norm.scale + norm.offset, 0.0, 1.0);
          const auto c = tf.evaluate(t);
          const double a = 1 - std::pow(1 - std::clamp(c[3], 0.0, 1.0), L / min_sp);
          for (int ch = 0; ch < 3; ++ch) acc[ch] += (1 - acc[3]) * a * c[ch];
          acc[3] += (1 - acc[3]) * a;
          return acc[3] >= s.termination_alpha;
        };
        bool done = false;
        for (int64_t k = 0; k < n_full && !done; ++k) done = segment((double(k) + 0.5) * step, step);
        if (!done && tail > 0) segment(double(n_full) * step + 0.5 * tail, tail);
      }
      double* px = &out[size_t(4) * (size_t(j) * s.width + i)];
      for (int ch = 0; ch < 3; ++ch) px[ch] = acc[ch] + (1 - acc[3]) * s.background[ch];
      px[3] = acc[3];
    }
  return out;
}

}  // namespace interfero::optics
