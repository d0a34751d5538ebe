#include <interfero/optics/white_light.hpp>

#include <interfero/optics/interference.hpp>

#include "pixel_filter.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace interfero::optics {

namespace {

// CIE 1931 2-degree standard observer, 380-780 nm at 5 nm (CIE 15, table T.4): xbar, ybar, zbar.
constexpr double kCmf[kWhiteSamples][3] = {
    {0.001368, 0.000039, 0.006450}, {0.002236, 0.000064, 0.010550}, {0.004243, 0.000120, 0.020050},
    {0.007650, 0.000217, 0.036210}, {0.014310, 0.000396, 0.067850}, {0.023190, 0.000640, 0.110200},
    {0.043510, 0.001210, 0.207400}, {0.077630, 0.002180, 0.371300}, {0.134380, 0.004000, 0.645600},
    {0.214770, 0.007300, 1.039050}, {0.283900, 0.011600, 1.385600}, {0.328500, 0.016840, 1.622960},
    {0.348280, 0.023000, 1.747060}, {0.348060, 0.029800, 1.782600}, {0.336200, 0.038000, 1.772110},
    {0.318700, 0.048000, 1.744100}, {0.290800, 0.060000, 1.669200}, {0.251100, 0.073900, 1.528100},
    {0.195360, 0.090980, 1.287640}, {0.142100, 0.112600, 1.041900}, {0.095640, 0.139020, 0.812950},
    {0.057950, 0.169300, 0.616200}, {0.032010, 0.208020, 0.465180}, {0.014700, 0.258600, 0.353300},
    {0.004900, 0.323000, 0.272000}, {0.002400, 0.407300, 0.212300}, {0.009300, 0.503000, 0.158200},
    {0.029100, 0.608200, 0.111700}, {0.063270, 0.710000, 0.078250}, {0.109600, 0.793200, 0.057250},
    {0.165500, 0.862000, 0.042160}, {0.225750, 0.914850, 0.029840}, {0.290400, 0.954000, 0.020300},
    {0.359700, 0.980300, 0.013400}, {0.433450, 0.994950, 0.008750}, {0.512050, 1.000000, 0.005750},
    {0.594500, 0.995000, 0.003900}, {0.678400, 0.978600, 0.002750}, {0.762100, 0.952000, 0.002100},
    {0.842500, 0.915400, 0.001800}, {0.916300, 0.870000, 0.001650}, {0.978600, 0.816300, 0.001400},
    {1.026300, 0.757000, 0.001100}, {1.056700, 0.694900, 0.001000}, {1.062200, 0.631000, 0.000800},
    {1.045600, 0.566800, 0.000600}, {1.002600, 0.503000, 0.000340}, {0.938400, 0.441200, 0.000240},
    {0.854450, 0.381000, 0.000190}, {0.751400, 0.321000, 0.000100}, {0.642400, 0.265000, 0.000050},
    {0.541900, 0.217000, 0.000030}, {0.447900, 0.175000, 0.000020}, {0.360800, 0.138200, 0.000010},
    {0.283500, 0.107000, 0.000000}, {0.218700, 0.081600, 0.000000}, {0.164900, 0.061000, 0.000000},
    {0.121200, 0.044580, 0.000000}, {0.087400, 0.032000, 0.000000}, {0.063600, 0.023200, 0.000000},
    {0.046770, 0.017000, 0.000000}, {0.032900, 0.011920, 0.000000}, {0.022700, 0.008210, 0.000000},
    {0.015840, 0.005723, 0.000000}, {0.011359, 0.004102, 0.000000}, {0.008111, 0.002929, 0.000000},
    {0.005790, 0.002091, 0.000000}, {0.004109, 0.001484, 0.000000}, {0.002899, 0.001047, 0.000000},
    {0.002049, 0.000740, 0.000000}, {0.001440, 0.000520, 0.000000}, {0.001000, 0.000361, 0.000000},
    {0.000690, 0.000249, 0.000000}, {0.000476, 0.000172, 0.000000}, {0.000332, 0.000120, 0.000000},
    {0.000235, 0.000085, 0.000000}, {0.000166, 0.000060, 0.000000}, {0.000117, 0.000042, 0.000000},
    {0.000083, 0.000030, 0.000000}, {0.000059, 0.000021, 0.000000}, {0.000042, 0.000015, 0.000000}};

// CIE standard illuminant D65, relative spectral power, 380-780 nm at 5 nm (CIE 15, table T.1).
constexpr double kD65[kWhiteSamples] = {
    49.9755, 52.3118, 54.6482, 68.7015, 82.7549, 87.1204, 91.4860, 92.4589, 93.4318, 90.0570, 86.6823,
    95.7736, 104.865, 110.936, 117.008, 117.410, 117.812, 116.336, 114.861, 115.392, 115.923, 112.367,
    108.811, 109.082, 109.354, 108.578, 107.802, 106.296, 104.790, 106.239, 107.689, 106.047, 104.405,
    104.225, 104.046, 102.023, 100.000, 98.1671, 96.3342, 96.0611, 95.7880, 92.2368, 88.6856, 89.3459,
    90.0062, 89.8026, 89.5991, 88.6489, 87.6987, 85.4936, 83.2886, 83.4939, 83.6992, 81.8630, 80.0268,
    80.1207, 80.2146, 81.2462, 82.2778, 80.2810, 78.2842, 74.0027, 69.7213, 70.6652, 71.6091, 72.9790,
    74.3490, 67.9765, 61.6040, 65.7448, 69.8856, 72.4863, 75.0870, 69.3398, 63.5927, 55.0054, 46.4182,
    56.6118, 66.8054, 65.0941, 63.3828};

// CIE standard illuminant A: a Planckian radiator at 2856 K, in the CIE's defining form (c2 = 1.435e7
// nm K with 2848 K: the same ratio as 1.4388e7 nm K with 2856 K), relative to 100 at 560 nm.
double illuminant_a(double nm) {
  const double c = 1.435e7 / 2848.0;
  return 100.0 * std::pow(560.0 / nm, 5) * (std::exp(c / 560.0) - 1.0) / (std::exp(c / nm) - 1.0);
}

double spd(Illuminant il, int i) { return il == Illuminant::D65 ? kD65[i] : illuminant_a(380.0 + 5.0 * i); }

// XYZ to linear sRGB (IEC 61966-2-1, D65 white).
constexpr double kM[3][3] = {{3.2404542, -1.5371385, -0.4985314}, {-0.9692660, 1.8760108, 0.0415560}, {0.0556434, -0.2040259, 1.0572252}};

}  // namespace

std::array<double, 3> illuminant_xyz(Illuminant il) {
  double xyz[3] = {0, 0, 0}, norm = 0;
  for (int i = 0; i < kWhiteSamples; ++i) {
    for (int k = 0; k < 3; ++k) xyz[k] += spd(il, i) * kCmf[i][k];
    norm += spd(il, i) * kCmf[i][1];
  }
  return {xyz[0] / norm, xyz[1] / norm, xyz[2] / norm};
}

std::array<WhiteSample, kWhiteSamples> white_weights(Illuminant il) {
  double norm = 0;
  for (int i = 0; i < kWhiteSamples; ++i) norm += spd(il, i) * kCmf[i][1];
  std::array<WhiteSample, kWhiteSamples> w{};
  for (int i = 0; i < kWhiteSamples; ++i) {
    const double s = spd(il, i) / norm;
    for (int r = 0; r < 3; ++r) w[size_t(i)].rgb[size_t(r)] = s * (kM[r][0] * kCmf[i][0] + kM[r][1] * kCmf[i][1] + kM[r][2] * kCmf[i][2]);
    w[size_t(i)].nm = 380.0 + 5.0 * i;
  }
  return w;
}

namespace {

// `gx`, `gy`: the retardation's change across the pixel (nm), for the fringe filter (footprint 0: off).
std::array<double, 3> colour(double gamma_nm, const WhiteLightSettings& s, const std::array<WhiteSample, kWhiteSamples>& w,
                             double footprint, double gx, double gy) {
  const double t = s.amplitude_ratio;
  std::array<double, 3> c{0, 0, 0};
  for (const auto& x : w) {
    const double a = footprint > 0 ? sinc_held(footprint * gx / x.nm) * sinc_held(footprint * gy / x.nm) : 1.0;
    const double delta = 2.0 * std::numbers::pi * gamma_nm / x.nm;
    double I;
    if (s.crossed) {
      I = 0.5 * (1.0 - a * std::cos(delta));  // sin^2(delta / 2), its fringe attenuated
    } else {
      const double phi = s.has_bias ? 2.0 * std::numbers::pi * s.bias_nm / x.nm : s.phase_rad;
      I = 2.0 * (1.0 + t * t + 2.0 * t * a * std::cos(delta + phi)) / ((1.0 + t) * (1.0 + t));
    }
    for (int r = 0; r < 3; ++r) c[size_t(r)] += x.rgb[size_t(r)] * I;
  }
  return c;
}

}  // namespace

std::array<double, 3> white_light_colour(double gamma_nm, const WhiteLightSettings& s) {
  return colour(gamma_nm, s, white_weights(s.illuminant), 0.0, 0.0, 0.0);
}

std::vector<double> reference_white_interference(const std::vector<double>& value, const std::vector<double>& dvr, int w,
                                                 int h, double modulation, double footprint, const WhiteLightSettings& s) {
  const auto weights = white_weights(s.illuminant);
  std::vector<double> out(size_t(4) * w * h);
  auto at = [&](int x, int y) { return value[size_t(y) * w + x] * s.nm_per_unit; };
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const auto [gx, gy] = detail::pixel_change(at, x, y, w, h);
      const auto c = colour(at(x, y), s, weights, footprint, gx, gy);
      double* px = &out[size_t(4) * (size_t(y) * w + x)];
      for (int k = 0; k < 3; ++k)
        px[k] = modulation * c[size_t(k)] + (dvr.empty() ? 0.0 : (1.0 - modulation) * dvr[size_t(4) * (size_t(y) * w + x) + k]);
      px[3] = 1.0;
    }
  return out;
}

}  // namespace interfero::optics
