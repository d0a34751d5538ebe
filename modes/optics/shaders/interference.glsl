// Two-beam interference, shared by PCVR, DICVR and their variants.
//
//   I = 2 cos^2(pi u + phi/2) = 1 + cos(2 pi u + phi) = 1 - cos(2 pi r),
//   u = d / lambda (d: OPD or dOPD),  r = fract(u + phi / 2 pi) - 1/2
//
// Precision to the phase (docs/numerics.md): d arrives as two words (the ray loop's compensated sum,
// IFO_CHANNEL_COMPENSATED_OUTPUT), u is formed from both in double where the device has
// shaderFloat64, else in float-float (the remainder of hi / lambda exact by fma), and phi joins u
// before the range reduction, so the cosine's argument stays in [-pi, pi]. (Forming 2 pi u + phi in
// float lost ~4e-3 rad at u ~ 1e4; a float d alone already costs 6e-4 fringe there.)
//
// Fringe anti-aliasing: where u is locally linear with per-pixel changes (dx, dy), the mean of
// cos(2 pi u + phi) over a square pixel is cos(2 pi u + phi) * sinc(dx) * sinc(dy). Past the first
// zero (|delta| >= 1) the side lobes would invert the contrast, so the factor is held at 0: fringes
// finer than a pixel fade to their mean, as a detector with that pixel size would record them.
#ifndef IFO_INTERFERENCE_GLSL
#define IFO_INTERFERENCE_GLSL

const float IFO_PI = 3.14159265358979323846;

float ifo_sinc_held(float x) {
  x = abs(x);
  if (x >= 1.0) return 0.0;
  if (x < 1e-3) return 1.0 - IFO_PI * IFO_PI * x * x / 6.0;
  return sin(IFO_PI * x) / (IFO_PI * x);
}

// r = fract(d / lambda + phase / 2 pi) - 1/2 for d = d2.x + d2.y and lambda = l2.x + l2.y (a
// wavelength the user gave keeps its double digits in two words; one computed here has l2.y = 0).
#if defined(IFO_HAS_FLOAT64) && !defined(IFO_FORCE_FLOAT_FLOAT)
float ifo_reduced_phase(vec2 d2, vec2 l2, float phase) {
  const double u = (double(d2.x) + double(d2.y)) / (double(l2.x) + double(l2.y)) +
                   double(phase) / (2.0LF * 3.14159265358979323846LF);
  return float(u - floor(u)) - 0.5;
}
float ifo_reduced_phase(vec2 d2, float lambda, float phase) { return ifo_reduced_phase(d2, vec2(lambda, 0.0), phase); }
#else
// a = hi + lo with at most 12 significant bits each (Veltkamp's split), so products of halves are exact.
void ifo_split(float a, out float hi, out float lo) {
  precise float t = 4097.0 * a;
  precise float h = t - (t - a);
  hi = h;
  lo = a - h;
}
float ifo_reduced_phase(vec2 d2, vec2 l2, float phase) {
  // u = q + (hi - q lambda + lo - q lambda_lo) / lambda with q = hi / lambda rounded. The remainder hi - q lambda
  // is formed exactly from Dekker's exact product q lambda = p + e (GLSL's fma was measured not to
  // be fused on lavapipe: with it the remainder kept q lambda's rounding, 2.9e-3 in intensity at
  // u = 1e4), and fract(q) is exact in float.
  const float lambda = l2.x;
  precise float q = d2.x / lambda;
  float qh, ql, lh, ll;
  ifo_split(q, qh, ql);
  ifo_split(lambda, lh, ll);
  precise float p = q * lambda;
  precise float e = ((qh * lh - p) + qh * ll + ql * lh) + ql * ll;
  precise float rem = (d2.x - p) - e;
  precise float u_lo = (rem + d2.y - q * l2.y) / lambda;
  precise float r = fract(q) + (u_lo + phase / (2.0 * IFO_PI));
  return fract(r) - 0.5;
}
float ifo_reduced_phase(vec2 d2, float lambda, float phase) { return ifo_reduced_phase(d2, vec2(lambda, 0.0), phase); }
#endif

// Two beams of amplitude ratio t: 2 (1 + t^2 + 2 t atten cos(2 pi u + phase)) / (1 + t)^2 from the
// reduced phase r (ifo_reduced_phase; cos(2 pi r) = -cos(2 pi u + phase)). t = 1: 1 + atten cos(...).
float ifo_two_beam(float r, float atten, float t) {
  return 2.0 * (1.0 + t * t - 2.0 * t * atten * cos(2.0 * IFO_PI * r)) / ((1.0 + t) * (1.0 + t));
}

#endif
