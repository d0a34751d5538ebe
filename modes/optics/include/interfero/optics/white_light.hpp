#pragma once
// White-light interference colours (the Michel-Levy chart): a two-beam intensity I(lambda) summed
// over 380-780 nm in 5 nm steps under a CIE illuminant with the CIE 1931 2-degree colour-matching
// functions, to XYZ and then linear sRGB. The tables are the CIE's (CIE 15: the 1931 standard
// observer and illuminant D65 at 5 nm; illuminant A from its defining Planck formula).
#include <array>
#include <string>
#include <vector>

namespace interfero::optics {

constexpr int kWhiteSamples = 81;  // 380, 385, ..., 780 nm

enum class Illuminant { D65, A };

// Per wavelength sample: the linear-sRGB weights M (S(lambda) [xbar, ybar, zbar](lambda)) / sum(S ybar),
// so that sum_i w_i I_i is the colour of a spectrum of relative intensity I_i (I = 1: the illuminant's
// own white, Y = 1); and the wavelength in nm.
struct WhiteSample {
  std::array<double, 3> rgb;
  double nm;
};
std::array<WhiteSample, kWhiteSamples> white_weights(Illuminant illuminant);

// The tristimulus XYZ of the illuminant's white (Y = 1), for checking the tables.
std::array<double, 3> illuminant_xyz(Illuminant illuminant);

struct WhiteLightSettings {
  Illuminant illuminant = Illuminant::D65;
  double nm_per_unit = 1.0;  // the OPD's length unit in nm: retardation Gamma = d * nm_per_unit
  bool crossed = false;      // crossed polars: I = sin^2(pi Gamma / lambda) (the Michel-Levy chart)
  double phase_rad = 0.0;    // otherwise the two-beam form 2 (1 + t^2 + 2 t cos(2 pi Gamma/lambda + phi)) / (1 + t)^2
  double amplitude_ratio = 1.0;
  bool has_bias = false;
  double bias_nm = 0.0;      // phi = 2 pi bias / lambda at each lambda instead of phase_rad
};

// The linear-sRGB colour of one retardation Gamma (nm), in double; `atten(lambda_nm)` the fringe
// filter's factor at each wavelength (1: none).
std::array<double, 3> white_light_colour(double gamma_nm, const WhiteLightSettings& s);

// The interference pass's white-light image (RGBA), as interfere_pass.glsl forms it: value (OPD,
// length units) width*height; dvr 4 per pixel or empty; the fringe filter with footprint
// `footprint_px` (0: off) per wavelength from the retardation's central differences.
std::vector<double> reference_white_interference(const std::vector<double>& value, const std::vector<double>& dvr, int width,
                                                 int height, double modulation, double footprint_px,
                                                 const WhiteLightSettings& s);

}  // namespace interfero::optics
