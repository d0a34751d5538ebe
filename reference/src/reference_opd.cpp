#include <interfero/reference/reference_opd.hpp>

#include <interfero/reference/reference_dvr.hpp>

#include <algorithm>
#include <cmath>
#include <functional>
#include <thread>

namespace interfero::optics {

ExactOpd::ExactOpd(const scene::Volume& v, const scene::VolumeStats& stats, const scene::IndexMap& f)
    : v_(v), norm_(scene::normalisation(v, stats)), f_(f), kinks_(f.kinks()) {
  // The clamp of t to [0, 1] is a kink too.
  kinks_.push_back(0.0);
  kinks_.push_back(1.0);
}

double ExactOpd::integrand(const glm::dvec3& p) const {
  const double texel = sample_trilinear(v_, p.x / v_.spacing[0], p.y / v_.spacing[1], p.z / v_.spacing[2]);
  return f_.evaluate(std::clamp(texel * norm_.scale + norm_.offset, 0.0, 1.0));
}

double ExactOpd::piece(const glm::dvec3& o, const glm::dvec3& d, double a, double b) const {
  const double m = 0.5 * (a + b);
  // The cell this piece lies in (clamped like the sampler); its corner values bound D on the piece.
  const glm::dvec3 pm = o + d * m;
  double lo = 1e300, hi = -1e300;
  int64_t i0[3];
  for (int ax = 0; ax < 3; ++ax)
    i0[ax] = std::clamp<int64_t>(int64_t(std::floor(pm[ax] / v_.spacing[ax] - 0.5)), -1, v_.dims[ax] - 1);
  for (int c = 0; c < 8; ++c) {
    int64_t idx[3];
    for (int ax = 0; ax < 3; ++ax) idx[ax] = std::clamp<int64_t>(i0[ax] + ((c >> ax) & 1), 0, v_.dims[ax] - 1);
    const double t = scene::stored_texel(v_, uint64_t((idx[2] * v_.dims[1] + idx[1]) * v_.dims[0] + idx[0])) * norm_.scale +
                     norm_.offset;
    lo = std::min(lo, t);
    hi = std::max(hi, t);
  }
  auto f = [&](double t) { return integrand(o + d * t); };
  const double fa = f(a), fm = f(m), fb = f(b);
  const double simpson = (b - a) / 6.0 * (fa + 4.0 * fm + fb);
  bool smooth = true;
  for (double k : kinks_) smooth = smooth && !(k > lo && k < hi);
  if (smooth) return simpson;
  // Adaptive Simpson where f's kinks may cut the piece, to 1e-12 of the piece's integral: each half
  // gets half the tolerance. (With a tolerance relative to each sub-interval's own value instead, a
  // map with kinks inside the data range never finished: a 2x2 image of the cell phantom with kinks
  // at 0.2 and 0.6 ran for more than 100 s; now an 8x8 image takes 1 ms.)
  const double tol = 1e-12 * std::max(std::abs(simpson), (b - a) * (std::abs(fa) + std::abs(fm) + std::abs(fb))) + 1e-300;
  // A budget of subdivisions a piece: the depth limit alone allows 2^40 of them, and on data whose
  // values are quantised (float data on a large baseline) with kinks inside cells the recursion ran
  // for most of an hour; past the budget the remaining intervals take their Richardson estimate.
  int budget = 1 << 16;
  std::function<double(double, double, double, double, double, double, double, int)> adapt =
      [&](double x0, double x1, double f0, double fmid, double f1, double whole, double t, int depth) -> double {
    const double xm = 0.5 * (x0 + x1);
    const double fl = f(0.5 * (x0 + xm)), fr = f(0.5 * (xm + x1));
    const double left = (xm - x0) / 6.0 * (f0 + 4.0 * fl + fmid);
    const double right = (x1 - xm) / 6.0 * (fmid + 4.0 * fr + f1);
    const double both = left + right;
    if (depth <= 0 || --budget <= 0 || std::abs(both - whole) <= 15.0 * t) return both + (both - whole) / 15.0;
    return adapt(x0, xm, f0, fl, fmid, left, 0.5 * t, depth - 1) + adapt(xm, x1, fmid, fr, f1, right, 0.5 * t, depth - 1);
  };
  return adapt(a, b, fa, fm, fb, simpson, tol, 40);
}

double ExactOpd::ray(const glm::dvec3& o, const glm::dvec3& d) const {
  double t0, t1;
  if (!intersect_box(o, d, v_.extent(), t0, t1)) return 0.0;
  if (slab_ && !slab_->clip(o, d, t0, t1)) return 0.0;
  std::vector<double> cuts = {t0, t1};
  for (int ax = 0; ax < 3; ++ax) {
    if (std::abs(d[ax]) < 1e-12) continue;
    for (int64_t k = 0; k + 1 < v_.dims[ax]; ++k) {
      const double t = ((double(k) + 0.5) * v_.spacing[ax] - o[ax]) / d[ax];
      if (t > t0 && t < t1) cuts.push_back(t);
    }
  }
  std::sort(cuts.begin(), cuts.end());
  double sum = 0;
  for (size_t i = 0; i + 1 < cuts.size(); ++i)
    if (cuts[i + 1] > cuts[i]) sum += piece(o, d, cuts[i], cuts[i + 1]);
  return sum;
}

namespace {
void parallel_rows(int height, const std::function<void(int)>& row) {
  const unsigned n = std::max(1u, std::thread::hardware_concurrency());
  std::vector<std::thread> pool;
  for (unsigned w = 0; w < n; ++w)
    pool.emplace_back([&, w] {
      for (int j = int(w); j < height; j += int(n)) row(j);
    });
  for (auto& t : pool) t.join();
}
}  // namespace

std::vector<double> ExactOpd::image(const scene::Camera& cam, int width, int height) const {
  const auto b = cam.ray_basis(width, height);
  std::vector<double> out(size_t(width) * height);
  parallel_rows(height, [&](int j) {
    for (int i = 0; i < width; ++i) {
      const double ci = i + 0.5, cj = j + 0.5;
      out[size_t(j) * width + i] = ray(b.o + ci * b.o_dx + cj * b.o_dy, glm::normalize(b.d + ci * b.d_dx + cj * b.d_dy));
    }
  });
  return out;
}

std::vector<double> ExactOpd::sheared_difference(const scene::Camera& cam, int width, int height, double sr,
                                                 double sd) const {
  const auto b = cam.ray_basis(width, height);
  const glm::dvec3 s = sr * cam.right + sd * cam.down;
  std::vector<double> out(size_t(width) * height);
  parallel_rows(height, [&](int j) {
    for (int i = 0; i < width; ++i) {
      const double ci = i + 0.5, cj = j + 0.5;
      const glm::dvec3 o = b.o + ci * b.o_dx + cj * b.o_dy;
      const glm::dvec3 d = glm::normalize(b.d + ci * b.d_dx + cj * b.d_dy);
      out[size_t(j) * width + i] = ray(o, d) - ray(o + s, d);
    }
  });
  return out;
}

}  // namespace interfero::optics
