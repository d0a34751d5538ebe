// The interference pass shared by PCVR and DICVR (and their variants): per pixel
//   I' = mu * (1 + A * cos(2 pi d / lambda + phi)) + (1 - mu) * I_dvr  =  2 mu cos^2(pi d/lambda + phi/2) + (1 - mu) I_dvr
// with A the pixel-box fringe attenuation (interference.glsl). Include after `#version 450` with:
//   HAS_DVR      the DVR colour is an input (mu < 1)
//   AUTO_LAMBDA  lambda comes from a 1x1 image written by robust_range.glsl
//   LAMBDA_IMAGE lambda per pixel from the wavelength field (wavelength_field.glsl), at B_LAMBDA
//   AUTO_PHASE   phi = pi/2 - 2 pi (d_mid / lambda), d_mid the specimen's OPD midpoint from a 1x1
//                image at B_PHASE (robust_range.glsl, SPECIMEN_MIDPOINT): d_mid sits on the cosine's
//                linear part at every pixel's lambda
//   B_DVR, B_LAMBDA, B_PHASE, B_OUT   binding numbers (inputs first, in the order declared to the host)
// Bindings: 0 the value image (OPD or dOPD, length units), then the optional inputs, then the output.
#extension GL_GOOGLE_include_directive : require
#include "interference.glsl"

layout(local_size_x = 8, local_size_y = 8) in;
layout(set = 0, binding = 0) uniform sampler2D in_value;
#ifdef HAS_DVR
layout(set = 0, binding = B_DVR) uniform sampler2D in_dvr;
#endif
#if defined(AUTO_LAMBDA) || defined(LAMBDA_IMAGE)
layout(set = 0, binding = B_LAMBDA) uniform sampler2D in_lambda;
#endif
#if defined(AUTO_PHASE) || defined(PHASE_IMAGE)
layout(set = 0, binding = B_PHASE) uniform sampler2D in_phase_mid;  // (PHASE_IMAGE: phi itself, rad)
#endif
layout(set = 0, binding = B_OUT, rgba32f) uniform writeonly image2D out_color;
layout(set = 0, binding = 15, std140) uniform Params {
  vec4 optics;   // x: wavelength (length units; unused with AUTO_LAMBDA), y: phase phi (rad), z: modulation mu,
                 // w: fringe-filter footprint in pixels (0 = off; 1 = the pixel box, what a detector records)
  ivec4 region;  // pixel rectangle [x0, x1) x [y0, y1) this mode covers
  vec4 beams;    // x: amplitude ratio t; y: bias retardation (length units), used when z > 0.5;
                 // w: the given wavelength's remainder (optics.x + beams.w is it in double)
  vec4 white_cfg;  // WHITE_LIGHT: x: nm per length unit; y > 0.5: crossed polars
  vec4 white[81];  // WHITE_LIGHT: xyz the linear-sRGB weight of each 5 nm sample, w its wavelength (nm)
} P;

// The value's two words (an R32F value has no second: g reads 0).
vec2 value2_at(ivec2 q) { return texelFetch(in_value, q, 0).rg; }
float value_at(ivec2 q) { return texelFetch(in_value, q, 0).r; }

// u = d / lambda at a pixel; in the multi-wavelength variants lambda varies over the screen, and the
// fringe filter's per-pixel change of u includes that variation.
float g_inv_lambda, g_lambda;
float lambda_at(ivec2 q) {
#ifdef LAMBDA_IMAGE
  return texelFetch(in_lambda, q, 0).r;
#else
  return g_lambda;
#endif
}
float u_at(ivec2 q) {
#ifdef LAMBDA_IMAGE
  return value_at(q) / texelFetch(in_lambda, q, 0).r;
#else
  return value_at(q) * g_inv_lambda;
#endif
}

// The neighbours a central difference at px uses (x left, x right, y up, y down), one-sided at the
// region's edge.
ivec4 neighbours(ivec2 px) {
  return ivec4(max(px.x - 1, P.region.x), min(px.x + 1, P.region.z - 1), max(px.y - 1, P.region.y),
               min(px.y + 1, P.region.w - 1));
}

void main() {
  const ivec2 px = ivec2(gl_GlobalInvocationID.xy);
  if (px.x >= IFO_OUT_WIDTH || px.y >= IFO_OUT_HEIGHT) return;
  if (any(lessThan(px, P.region.xy)) || any(greaterThanEqual(px, P.region.zw))) {
    imageStore(out_color, px, vec4(0.0));
    return;
  }
#if defined(AUTO_LAMBDA)
  g_lambda = texelFetch(in_lambda, ivec2(0), 0).r;
#else
  g_lambda = P.optics.x;
#endif
  g_inv_lambda = 1.0 / g_lambda;
  float atten = 1.0;
  if (P.optics.w > 0.0) {
    // Per-pixel change of u along each image axis.
    const ivec4 nb = neighbours(px);
    const float dx = nb.y > nb.x ? (u_at(ivec2(nb.y, px.y)) - u_at(ivec2(nb.x, px.y))) / float(nb.y - nb.x) : 0.0;
    const float dy = nb.w > nb.z ? (u_at(ivec2(px.x, nb.w)) - u_at(ivec2(px.x, nb.z))) / float(nb.w - nb.z) : 0.0;
    atten = ifo_sinc_held(P.optics.w * dx) * ifo_sinc_held(P.optics.w * dy);
  }
  const float mu = P.optics.z;
#ifdef WHITE_LIGHT
  // White light: the two-beam (or crossed-polars) intensity at each of 81 wavelengths, weighted by
  // the illuminant and the colour-matching functions into linear sRGB (white_light.hpp); the fringe
  // filter per wavelength, from the retardation's change across the pixel (nm).
  {
    const float nm = P.white_cfg.x;
    float gx = 0.0, gy = 0.0;
    if (P.optics.w > 0.0) {
      const ivec4 nb = neighbours(px);
      gx = nb.y > nb.x ? nm * (value_at(ivec2(nb.y, px.y)) - value_at(ivec2(nb.x, px.y))) / float(nb.y - nb.x) : 0.0;
      gy = nb.w > nb.z ? nm * (value_at(ivec2(px.x, nb.w)) - value_at(ivec2(px.x, nb.z))) / float(nb.w - nb.z) : 0.0;
    }
    const vec2 d2 = value2_at(px);
    vec3 sum = vec3(0.0);
    for (int i = 0; i < 81; ++i) {
      const float lnm = P.white[i].w;
      const float a = P.optics.w > 0.0 ? ifo_sinc_held(P.optics.w * gx / lnm) * ifo_sinc_held(P.optics.w * gy / lnm) : 1.0;
      float I;
      if (P.white_cfg.y > 0.5) {
        // sin^2(pi Gamma / lambda) = (1 + cos(2 pi r)) / 2, r the reduced phase of Gamma / lambda
        I = 0.5 * (1.0 + a * cos(2.0 * IFO_PI * ifo_reduced_phase(d2, lnm / nm, 0.0)));
      } else {
        const float phi = P.beams.z > 0.5 ? 2.0 * IFO_PI * P.beams.y * nm / lnm : P.optics.y;
        I = ifo_two_beam(ifo_reduced_phase(d2, lnm / nm, phi), a, P.beams.x);
      }
      sum += P.white[i].xyz * I;
    }
    vec3 cw = P.optics.z * sum;
#ifdef HAS_DVR
    cw += (1.0 - P.optics.z) * texelFetch(in_dvr, px, 0).rgb;
#endif
    imageStore(out_color, px, vec4(cw, 1.0));
    return;
  }
#endif
  const float lambda = lambda_at(px);
#if defined(AUTO_LAMBDA) || defined(LAMBDA_IMAGE)
  const vec2 lambda2 = vec2(lambda, 0.0);
#else
  const vec2 lambda2 = vec2(lambda, P.beams.w);
#endif
  // phi: the plate's, a DIC bias retardation's at this pixel's lambda, or the automatic phase's.
#ifdef AUTO_PHASE
  // cos^2(pi d / lambda + phi / 2) is steepest where its argument is pi/4: phi = pi/2 - 2 pi d_mid /
  // lambda, with d_mid / lambda reduced first (ifo_reduced_phase gives fract - 1/2; a 2 pi multiple
  // is no change). Intensity then falls as the OPD grows through d_mid: positive phase contrast.
  const float r_mid = ifo_reduced_phase(vec2(texelFetch(in_phase_mid, ivec2(0), 0).r, 0.0), lambda2, 0.0) + 0.5;
  const float phi = 0.5 * IFO_PI - 2.0 * IFO_PI * r_mid;
#elif defined(PHASE_IMAGE)
  // One phi for the image (a multi-wavelength mode's automatic phase, auto_phase.glsl at the
  // reference wavelength): one phase plate, so the medium's intensity is the same at every lambda.
  const float phi = texelFetch(in_phase_mid, ivec2(0), 0).r;
#else
  const float phi = P.beams.z > 0.5 ? 2.0 * IFO_PI * P.beams.y / lambda : P.optics.y;
#endif
  vec3 c = vec3(mu * ifo_two_beam(ifo_reduced_phase(value2_at(px), lambda2, phi), atten, P.beams.x));
#ifdef HAS_DVR
  c += (1.0 - mu) * texelFetch(in_dvr, px, 0).rgb;
#endif
  imageStore(out_color, px, vec4(c, 1.0));
}
