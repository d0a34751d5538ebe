// The automatic phase in use, as one value (1x1 R32F, rad): phi = pi/2 - 2 pi fract(d_mid / lambda),
// the rule interfere_pass.glsl applies at every pixel (AUTO_PHASE), for a mode with one wavelength
// for the whole image, or at a multi-wavelength mode's reference wavelength (the geometric mean of
// its control points'), whose every pixel then takes this one phi (interfere_pass.glsl's
// PHASE_IMAGE). It is the mode's scalar `phase_rad`: what a viewer shows while the phase is
// automatic, and where a user who takes it over starts from. Bindings: 0 the specimen's OPD midpoint
// (1x1, length units), 1 the automatic wavelength (1x1, with AUTO_LAMBDA), B_OUT the output; 15 Params.
// Include after `#version 450`.
#extension GL_GOOGLE_include_directive : require
#include "interference.glsl"
layout(local_size_x = 1, local_size_y = 1) in;
layout(set = 0, binding = 0) uniform sampler2D in_phase_mid;
#ifdef AUTO_LAMBDA
layout(set = 0, binding = 1) uniform sampler2D in_lambda;
#endif
layout(set = 0, binding = B_OUT, r32f) uniform writeonly image2D out_phase;
layout(set = 0, binding = 15, std140) uniform Params {
  vec4 lambda;  // x: the given wavelength (length units), y: its remainder (unused with AUTO_LAMBDA)
} P;

void main() {
#ifdef AUTO_LAMBDA
  const vec2 lambda2 = vec2(texelFetch(in_lambda, ivec2(0), 0).r, 0.0);
#else
  const vec2 lambda2 = P.lambda.xy;
#endif
  const float r_mid = ifo_reduced_phase(vec2(texelFetch(in_phase_mid, ivec2(0), 0).r, 0.0), lambda2, 0.0) + 0.5;
  imageStore(out_phase, ivec2(0), vec4(0.5 * IFO_PI - 2.0 * IFO_PI * r_mid, 0.0, 0.0, 0.0));
}
