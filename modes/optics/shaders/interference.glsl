// Two-beam interference, shared by PCVR, DICVR and their variants.
//
//   I = 2 cos^2(pi u + phi/2) = 1 + cos(2 pi u + phi),   u = d / lambda (d: OPD or dOPD)
//
// Range reduction: forming 2*pi*u in float loses ~4e-3 rad at u ~ 1e4 (LAVAPIPE.md), so the phase
// is taken from fract(u) and the centred form -cos(2 pi (fract(u) - 1/2) + phi) keeps the argument
// within [-pi, pi] + phi, where GLSL's cos is accurate.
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

// 1 + atten * cos(2 pi u + phase), range-reduced.
float ifo_two_beam(float u, float phase, float atten) {
  precise float r = fract(u) - 0.5;
  return 1.0 - atten * cos(2.0 * IFO_PI * r + phase);
}

#endif
