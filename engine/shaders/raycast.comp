#version 450
// The shared ray loop. One dispatch over a screen region computes every channel requested for it
// (CH_DVR_COLOR today; the OPD channels join this same loop), so a volume sample is read once.
//
// Discrete model (the CPU reference in engine/optics implements the same):
//   the ray inside the box, [t0, t1], is cut into floor(len/step) segments of length `step` and one
//   shorter tail segment (when len is not a whole number of steps);
//   each segment is sampled once at its midpoint (trilinear, texel centres at i + 1/2);
//   DVR: the transfer function is evaluated exactly (piecewise linear, no lookup table), and
//   alpha_seg = 1 - (1 - alpha_tf)^(L / ref_length); front-to-back "over"; stop at `terminate`.
//
// Specialisation (defines, one cached pipeline per variant):
//   CH_DVR_COLOR   write the DVR colour channel
//   TF_SEGMENTS    number of transfer-function segments (points - 1): the loop over them unrolls
//   BARE_SAMPLING  benchmark ceiling: sample along the same rays and do nothing else
//   STEP_IS_REF    step == reference length, so full segments need no pow() (measured: pow costs
//                  ~20 % of a DVR frame on lavapipe); the short last segment still gets it.
#extension GL_GOOGLE_include_directive : require
#include "ray_common.glsl"

#ifndef TF_SEGMENTS
#define TF_SEGMENTS 1
#endif
#define TF_MAX_SEGMENTS 31

layout(local_size_x = 8, local_size_y = 8) in;

layout(set = 0, binding = 0) uniform sampler3D u_volume;
layout(set = 0, binding = 2, std140) uniform RayParams {
  vec4 o, o_dx, o_dy;
  vec4 d, d_dx, d_dy;
  vec4 extent;      // xyz: box size (length units); w: step (length units)
  vec4 inv_extent;  // xyz: 1 / box size; w: 1 / reference length for opacity (one voxel of the smallest spacing)
  vec4 background;  // rgb, linear
  vec4 norm;        // x: scale, y: offset (normalised value = texel * scale + offset); z: termination alpha
  ivec4 region;     // pixel rectangle [x0, x1) x [y0, y1)
  // Transfer function as a sum of clamped ramps: rgba(t) = base + sum_i slope_i * clamp((t - t_i) * inv_dt_i, 0, 1)
  vec4 tf_base;
  vec4 tf_slope[TF_MAX_SEGMENTS];
  vec4 tf_seg[TF_MAX_SEGMENTS];  // x: t_i, y: 1 / (t_{i+1} - t_i) (a huge number for a jump)
} P;
#ifdef CH_DVR_COLOR
layout(set = 0, binding = 3, rgba32f) uniform writeonly image2D o_dvr;
#endif

// The transfer function, copied out of the uniform block once per ray: lavapipe does not hoist
// uniform-array loads out of the sample loop (measured: 125 ms against 98 ms a frame).
#define TF_N max(TF_SEGMENTS, 1)
vec4 g_tf_base;
vec4 g_tf_slope[TF_N];
vec2 g_tf_seg[TF_N];

vec4 classify(float t) {
  vec4 c = g_tf_base;
  for (int i = 0; i < TF_SEGMENTS; ++i) c += g_tf_slope[i] * clamp((t - g_tf_seg[i].x) * g_tf_seg[i].y, 0.0, 1.0);
  return c;
}

// One segment of length L sampled at its midpoint p. `full` is a literal at each call site, so the
// opacity correction of full segments is resolved at compile time. Returns true to stop the ray.
bool integrate_segment(vec3 p, float L, const bool full, inout vec4 acc) {
  const float v = clamp(textureLod(u_volume, p * P.inv_extent.xyz, 0.0).r * P.norm.x + P.norm.y, 0.0, 1.0);
#ifdef BARE_SAMPLING
  // The throughput ceiling `bench` reports beside each mode: the same rays and samples, nothing else.
  acc += vec4(v, L, 0.0, 0.0);
  return false;
#endif
#ifdef CH_DVR_COLOR
  const vec4 c = classify(v);
  float a = clamp(c.a, 0.0, 1.0);
#ifdef STEP_IS_REF
  if (!full) a = 1.0 - pow(1.0 - a, L * P.inv_extent.w);
#else
  a = 1.0 - pow(1.0 - a, L * P.inv_extent.w);
#endif
  acc.rgb += (1.0 - acc.a) * a * c.rgb;
  acc.a += (1.0 - acc.a) * a;
  if (acc.a >= P.norm.z) return true;
#endif
  return false;
}

void main() {
  ivec2 px = ivec2(gl_GlobalInvocationID.xy) + P.region.xy;
  if (px.x >= P.region.z || px.y >= P.region.w) return;
  Ray ray = pixel_ray(vec2(px) + 0.5, P.o.xyz, P.o_dx.xyz, P.o_dy.xyz, P.d.xyz, P.d_dx.xyz, P.d_dy.xyz);
  vec4 acc = vec4(0.0);
  g_tf_base = P.tf_base;
  for (int i = 0; i < TF_SEGMENTS; ++i) {
    g_tf_slope[i] = P.tf_slope[i];
    g_tf_seg[i] = P.tf_seg[i].xy;
  }
  float t0, t1;
  if (intersect_box(ray, P.extent.xyz, t0, t1)) {
    const float step = P.extent.w;
    const float len = t1 - t0;
    // Full segments first, then the one shorter tail segment outside the loop (a per-sample
    // "is this the last one" test costs ~20 % on lavapipe's SIMD lanes).
    const int n_full = int(floor(len / step));
    const float tail = len - float(n_full) * step;
    const vec3 entry = ray.origin + ray.dir * t0;
    bool done = false;
    for (int k = 0; k < n_full; ++k) {
      if (integrate_segment(entry + ray.dir * ((float(k) + 0.5) * step), step, true, acc)) {
        done = true;
        break;
      }
    }
    if (!done && tail > 0.0) integrate_segment(entry + ray.dir * (float(n_full) * step + 0.5 * tail), tail, false, acc);
  }
#ifdef CH_DVR_COLOR
  imageStore(o_dvr, px, vec4(acc.rgb + (1.0 - acc.a) * P.background.rgb, acc.a));
#endif
}
