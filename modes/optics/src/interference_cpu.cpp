#include <interfero/optics/interference.hpp>

#include "pixel_filter.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace interfero::optics {

double sinc_held(double x) {
  x = std::abs(x);
  if (x >= 1.0) return 0.0;
  if (x < 1e-8) return 1.0;
  return std::sin(std::numbers::pi * x) / (std::numbers::pi * x);
}

std::vector<double> reference_interference(const std::vector<double>& value, const std::vector<double>& dvr, int w,
                                           int h, const InterferenceSettings& s) {
  return reference_interference(value, dvr, w, h, s, {});
}

std::vector<double> reference_interference(const std::vector<double>& value, const std::vector<double>& dvr, int w,
                                           int h, const InterferenceSettings& s, const std::vector<double>& lambda) {
  std::vector<double> out(size_t(4) * w * h);
  auto u = [&](int x, int y) {
    const size_t i = size_t(y) * w + x;
    return value[i] / (lambda.empty() ? s.wavelength : lambda[i]);
  };
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      double a = 1.0;
      if (s.fringe_filter) {
        const auto [dx, dy] = detail::pixel_change(u, x, y, w, h);
        a = sinc_held(s.fringe_footprint_px * dx) * sinc_held(s.fringe_footprint_px * dy);
      }
      const double l = lambda.empty() ? s.wavelength : lambda[size_t(y) * w + x];
      const double phi = s.bias_retardation ? 2.0 * std::numbers::pi * *s.bias_retardation / l : s.phase_rad;
      const double t = s.amplitude_ratio;
      const double fringe =
          2.0 * (1.0 + t * t + 2.0 * t * a * std::cos(2.0 * std::numbers::pi * u(x, y) + phi)) / ((1.0 + t) * (1.0 + t));
      double* px = &out[size_t(4) * (size_t(y) * w + x)];
      for (int c = 0; c < 3; ++c)
        px[c] = s.modulation * fringe + (dvr.empty() ? 0.0 : (1.0 - s.modulation) * dvr[size_t(4) * (size_t(y) * w + x) + c]);
      px[3] = 1.0;
    }
  return out;
}

double auto_wavelength(const std::vector<double>& value, int w, int h, int stride) {
  std::vector<double> v;
  for (int y = 0; y < h; y += stride)
    for (int x = 0; x < w; x += stride) v.push_back(value[size_t(y) * w + x]);
  if (v.empty()) return 1.0;
  std::sort(v.begin(), v.end());
  auto q = [&](double p) { return v[std::min(v.size() - 1, size_t(p * double(v.size())))]; };
  const double l = 4.0 * (q(0.99) - q(0.01));
  return l > 0 ? l : 1.0;
}

double auto_phase_midpoint(const std::vector<double>& value, int w, int h, int stride) {
  std::vector<double> v;
  for (int y = 0; y < h; y += stride)
    for (int x = 0; x < w; x += stride)
      if (value[size_t(y) * w + x] != 0.0) v.push_back(value[size_t(y) * w + x]);
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  auto q = [&](double p) { return v[std::min(v.size() - 1, size_t(p * double(v.size())))]; };
  return 0.5 * (q(0.01) + q(0.99));
}

}  // namespace interfero::optics

namespace interfero::optics {

std::vector<double> wavelength_field(const std::vector<std::array<double, 3>>& pts, int w, int h) {
  std::vector<double> out(size_t(w) * h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      double sw = 0, swl = 0;
      for (const auto& p : pts) {
        const double wt = 1.0 / (1.0 + std::hypot(x + 0.5 - p[0], y + 0.5 - p[1]));
        sw += wt;
        swl += wt * p[2];
      }
      out[size_t(y) * w + x] = swl / sw;
    }
  return out;
}

}  // namespace interfero::optics
