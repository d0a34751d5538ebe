#pragma once
// CPU reference of the interference pass (interfere_pass.glsl) in double precision:
//   I' = mu (1 + A cos(2 pi d/lambda + phi)) + (1 - mu) I_dvr,  A = sinc_held(dx) sinc_held(dy)
// with dx, dy central differences of d/lambda (one-sided at the region's edges).

#include <array>
#include <optional>
#include <vector>

namespace interfero::optics {

double sinc_held(double x);

struct InterferenceSettings {
  double wavelength = 1, phase_rad = 0, modulation = 0.5;
  bool fringe_filter = true;
  double fringe_footprint_px = 1.0;
  double amplitude_ratio = 1.0;            // t: I = 2 (1 + t^2 + 2 t a cos delta) / (1 + t)^2
  std::optional<double> bias_retardation;  // instead of phase_rad: phi = 2 pi bias / lambda per pixel
};

// value: width*height (OPD or dOPD); dvr: 4 per pixel or empty (mu = 1). Returns RGBA.
std::vector<double> reference_interference(const std::vector<double>& value, const std::vector<double>& dvr, int width,
                                           int height, const InterferenceSettings& s);
// The same with lambda per pixel (width*height, the multi-wavelength field) instead of s.wavelength:
// u = d / lambda(x), so the fringe filter's change of u includes lambda's own variation.
std::vector<double> reference_interference(const std::vector<double>& value, const std::vector<double>& dvr, int width,
                                           int height, const InterferenceSettings& s, const std::vector<double>& lambda);

// The automatic wavelength rule on exact data: 4 * (P99 - P1) over every `stride`-th pixel.
double auto_wavelength(const std::vector<double>& value, int width, int height, int stride = 2);
// The automatic phase's OPD midpoint on exact data: (P1 + P99) / 2 over every `stride`-th pixel whose
// value is not 0 (0 when none is); phi = pi/2 - 2 pi midpoint / lambda.
double auto_phase_midpoint(const std::vector<double>& value, int width, int height, int stride = 2);

}  // namespace interfero::optics

namespace interfero::optics {

// The multi-wavelength field in double: lambda(x) = sum w_i lambda_i / sum w_i, w_i = 1/(1 + |x - x_i|),
// x the pixel centre, points (x_i, y_i) in pixels.
std::vector<double> wavelength_field(const std::vector<std::array<double, 3>>& points_px, int width, int height);

}  // namespace interfero::optics
