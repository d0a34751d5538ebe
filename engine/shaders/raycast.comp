#version 450
// The shared ray loop. One dispatch over a screen region computes every channel requested for it,
// so a volume sample is read once whatever number of modes use it:
//   CH_DVR_COLOR  emission-absorption colour over the background (RGBA)
//   CH_OPD        optical path difference d = integral of f(D) ds over the whole ray (length units)
//   CH_DOPD       sheared-pair differential OPD: integral of f(D(x)) - f(D(x + s)) ds (length units)
//
// Discrete model (the CPU references in engine/optics implement the same, or the exact integral):
//   a ray's interval inside the box is cut into segments of length `step` plus one shorter tail;
//   each segment is sampled once at its midpoint (trilinear, texel centres at i + 1/2); DVR uses
//   alpha_seg = 1 - (1 - alpha_tf)^(L / ref_length) and front-to-back "over", and stops compositing
//   at `terminate` -- but the OPD channels always integrate to the exit (no early termination).
//   With the sheared twin, the interval both rays share is the "core" (same midpoints, one segment
//   grid, so the per-sample difference is taken at identical ray parameters); where only one ray is
//   inside the box, each ray's part of a segment is sampled at its own midpoint and length.
//
// Numerics: OPD and dOPD are summed with compensated (Kahan) summation marked `precise`, so the
// compiler keeps the compensation (SPIR-V NoContraction); otherwise it folds it into a naive sum.
//
// Specialisation (defines, one cached pipeline per variant):
//   TF_SEGMENTS / IDX_SEGMENTS  number of transfer-function / index-map ramps (the loops unroll)
//   STEP_IS_REF    step == reference length: full segments need no pow() (measured ~20 % of a frame)
//   SLAB           the specimen slicer: only the slab between two parallel planes is integrated
//   RAY_SETUP_DOUBLE  per-ray setup (ray, box interval, entry point) in double (shaderFloat64)
//   BARE_SAMPLING  benchmark ceiling: sample along the same rays and do nothing else
//   SKIP_EMPTY     empty-space skipping: cells of the occupancy grid (8 voxels a side, the brick
//                  layout's cells) whose value range can make no sample contribute to any channel
//                  asked for (opacity 0 for DVR, f = 0 for OPD/dOPD, over the trilinear footprint's
//                  range) are stepped over in front of and behind the occupied part of each ray,
//                  segment grid unchanged: skipped samples would have added exactly nothing, so
//                  every channel stays what the full loop computes.
//   BRICK_AXIS     a bricked volume (render/volume_texture.hpp): this dispatch reads one brick, cut
//                  across axis BRICK_AXIS, and adds the samples the brick owns to what the earlier
//                  bricks left in the output images. Every dispatch walks the same global segment
//                  grid (same midpoints, same lengths), and each sample point -- primary and twin
//                  separately -- is owned by exactly one brick, so the sums are the single image's.
//                  A ray meets the bricks in index order or its reverse: the renderer sweeps them
//                  both ways when rays of both directions exist, and a pixel joins only the sweep
//                  of its own direction, so DVR compositing (and its termination) stays front to
//                  back, continuing from the stored colour and opacity.
#extension GL_GOOGLE_include_directive : require
#include "ray_common.glsl"

#ifdef RAY_SETUP_DOUBLE
#define real double
#define real3 dvec3
#define RayR RayD
#else
#define real float
#define real3 vec3
#define RayR Ray
#endif

#ifndef TF_SEGMENTS
#define TF_SEGMENTS 1
#endif
#ifndef IDX_SEGMENTS
#define IDX_SEGMENTS 1
#endif
#define TF_MAX_SEGMENTS 31
#define IDX_MAX_SEGMENTS 15

layout(local_size_x = 8, local_size_y = 8) in;

layout(set = 0, binding = 0) uniform sampler3D u_volume;
layout(set = 0, binding = 2, std140) uniform RayParams {
  // The camera's ray basis and the shear in double, first so that std140 puts them at offset 0
  // (read only with RAY_SETUP_DOUBLE, when the device has shaderFloat64).
  dvec4 o64, o_dx64, o_dy64, d64, d_dx64, d_dy64, shear64;
  dvec4 slab64;     // xyz: slab normal; w: dot(slab centre, normal) (SLAB)
  vec4 o, o_dx, o_dy;
  vec4 d, d_dx, d_dy;
  vec4 extent;      // xyz: box size (length units); w: step (length units)
  vec4 inv_extent;  // xyz: 1 / box size; w: 1 / reference length for opacity (one voxel of the smallest spacing)
  vec4 background;  // rgb, linear
  vec4 norm;        // x: scale, y: offset (normalised value = texel * scale + offset); z: termination alpha; w: index-map base
  ivec4 region;     // pixel rectangle [x0, x1) x [y0, y1)
  vec4 shear;       // xyz: offset of the twin ray, length units (the image-plane shear in world space)
  vec4 slab;        // xyz: slab normal; w: dot(slab centre, normal) (SLAB)
  vec4 slab_half;   // x: half the slab's thickness, length units
  vec4 circle;      // a circular lens: xy centre, z radius (pixels, with a margin); w > 0.5 when in use
  // Transfer function as a sum of clamped ramps: rgba(t) = base + sum_i slope_i * clamp((t - t_i) * inv_dt_i, 0, 1)
  vec4 tf_base;
  vec4 tf_slope[TF_MAX_SEGMENTS];
  vec4 tf_seg[TF_MAX_SEGMENTS];  // x: t_i, y: 1 / (t_{i+1} - t_i) (a huge number for a jump)
  // Refractive-index map f(t) (n = 1 + f), same form: base (norm.w) + sum_i z_i * clamp((t - x_i) * y_i, 0, 1)
  vec4 idx_ramp[IDX_MAX_SEGMENTS];
  // BRICK_AXIS: x, y: owned range along the axis [lo, hi) (length units, +-huge at the volume's
  // faces); z: where the brick's image starts along the axis, w: 1 / its length (length units).
  vec4 brick;
  // x: the sweep this dispatch belongs to (+1 increasing, -1 decreasing, 0 every pixel);
  // y > 0.5: last dispatch of the sweep (add the background).
  vec4 brick_sweep;
  // SKIP_EMPTY: xyz: cells per length unit along each axis; w: the occupancy bits that matter here
  // (1: opacity > 0 somewhere in the cell, 2: f != 0 somewhere).
  vec4 cells;
  ivec4 cell_dims;
} P;
#ifdef SKIP_EMPTY
// One byte a cell, four to a word, x fastest: a buffer load is far cheaper on lavapipe than an
// image fetch (measured: a cell step through a 3D R8_UINT image cost about two trilinear samples).
layout(set = 0, binding = 6, std430) readonly buffer Occupancy { uint occupancy[]; };
#endif
#ifdef BRICK_AXIS
#define OUT_ACCESS  // read (what the earlier bricks summed) and written
#else
#define OUT_ACCESS writeonly
#endif
#ifdef CH_DVR_COLOR
layout(set = 0, binding = 3, rgba32f) uniform OUT_ACCESS image2D o_dvr;
#endif
#ifdef CH_OPD
layout(set = 0, binding = 4, r32f) uniform OUT_ACCESS image2D o_opd;
#endif
#ifdef CH_DOPD
layout(set = 0, binding = 5, r32f) uniform OUT_ACCESS image2D o_dopd;
#endif

// What the loops read, copied out of the uniform block once per ray: lavapipe does not hoist
// uniform-array loads out of the sample loop (measured: 125 ms against 98 ms a frame).
#define TF_N max(TF_SEGMENTS, 1)
#define IDX_N max(IDX_SEGMENTS, 1)
vec4 g_tf_base;
vec4 g_tf_slope[TF_N];
vec2 g_tf_seg[TF_N];
float g_idx_base;
vec3 g_idx_ramp[IDX_N];

vec4 g_acc = vec4(0.0);  // DVR: premultiplied colour, alpha
bool g_dvr_done = false;
// Kahan sums and compensations, zeroed in main (a `precise` global with an initializer makes
// glslang 12 emit invalid SPIR-V, so the precision lives on the temporaries below instead).
float g_opd, g_opd_c, g_dopd, g_dopd_c;
vec3 g_shear;  // the twin's offset in float (the core's per-sample difference)

float density(vec3 p) {
  vec3 c = p * P.inv_extent.xyz;
#ifdef BRICK_AXIS
  c[BRICK_AXIS] = (p[BRICK_AXIS] - P.brick.z) * P.brick.w;
#endif
  return clamp(textureLod(u_volume, c, 0.0).r * P.norm.x + P.norm.y, 0.0, 1.0);
}

#ifdef SKIP_EMPTY
ivec3 cell_of(vec3 p) { return clamp(ivec3(floor(p * P.cells.xyz)), ivec3(0), P.cell_dims.xyz - 1); }

bool cell_empty(ivec3 c) {
  const uint i = uint(c.x + P.cell_dims.x * (c.y + P.cell_dims.y * c.z));
  return ((occupancy[i >> 2] >> ((i & 3u) * 8u)) & uint(P.cells.w)) == 0u;
}

// Per ray: 1 / dir (huge along axes the ray runs parallel to) and which face it leaves by.
vec3 g_inv_dir;
vec3 g_exit_side;  // 1 where dir > 0 (the cell's upper face), 0 otherwise

void cell_walk_setup(vec3 dir) {
  for (int a = 0; a < 3; ++a) g_inv_dir[a] = abs(dir[a]) > 1e-12 ? 1.0 / dir[a] : 3.0e38;
  g_exit_side = vec3(greaterThan(dir, vec3(0.0)));
}

// Ray parameter (from `origin`) where the ray leaves cell c.
float cell_exit(ivec3 c, vec3 origin, vec3 dir) {
  const vec3 face = (vec3(c) + g_exit_side) / P.cells.xyz;
  const vec3 t = (face - origin) * g_inv_dir;
  return min(min(abs(g_inv_dir.x) < 1e38 ? t.x : 3.0e38, abs(g_inv_dir.y) < 1e38 ? t.y : 3.0e38),
             abs(g_inv_dir.z) < 1e38 ? t.z : 3.0e38);
}

// Ray parameter (from `origin`) where the ray enters cell c.
float cell_entry(ivec3 c, vec3 origin, vec3 dir) {
  const vec3 face = (vec3(c) + (1.0 - g_exit_side)) / P.cells.xyz;
  const vec3 t = (face - origin) * g_inv_dir;
  return max(max(abs(g_inv_dir.x) < 1e38 ? t.x : -3.0e38, abs(g_inv_dir.y) < 1e38 ? t.y : -3.0e38),
             abs(g_inv_dir.z) < 1e38 ? t.z : -3.0e38);
}

// The first segment at or after k + 1 whose sample may lie outside the cell(s): samples before it
// sit at least 1 % of a step inside, and a sample that strays a rounding error out still reads only
// the cell's footprint (its range includes the voxel beyond each face).
int next_segment(int k, float t_exit, float step) { return max(k + 1, int(floor(t_exit / step - 0.5 - 0.01))); }
// The last segment at or before k - 1 whose sample may lie before the cell(s) entered at t_entry.
int prev_segment(int k, float t_entry, float step) { return min(k - 1, int(ceil(t_entry / step - 0.5 + 0.01)) - 1); }

// Narrows the segments [ka, kb) to those from the first to the last sample whose cell (or the
// twin's, at `shift` from it) is occupied: the empty space in front and behind costs one cheap
// step a cell and no sample. Skipping inside the occupied span was measured slower twice (per-cell
// checks in the sample loop: lavapipe runs a masked-off sample anyway, a skip step cost about three
// samples; alternating skip and sample loops: the SIMD lanes wait for each other, 66 against 47 ms
// on the VTK peer's scene).
void occupied_segments(vec3 origin, vec3 dir, float step, vec3 shift, inout int ka, inout int kb) {
  int k = ka;
  while (k < kb) {
    const vec3 p = origin + dir * ((float(k) + 0.5) * step);
    const ivec3 c = cell_of(p), d = cell_of(p + shift);
    if (!(cell_empty(c) && cell_empty(d))) break;
    k = next_segment(k, min(cell_exit(c, origin, dir), cell_exit(d, origin + shift, dir)), step);
  }
  ka = min(k, kb);
  k = kb - 1;
  while (k >= ka) {
    const vec3 p = origin + dir * ((float(k) + 0.5) * step);
    const ivec3 c = cell_of(p), d = cell_of(p + shift);
    if (!(cell_empty(c) && cell_empty(d))) break;
    k = prev_segment(k, max(cell_entry(c, origin, dir), cell_entry(d, origin + shift, dir)), step);
  }
  kb = max(k + 1, ka);
}
#endif

#ifdef BRICK_AXIS
bool owned(vec3 p) { return p[BRICK_AXIS] >= P.brick.x && p[BRICK_AXIS] < P.brick.y; }
#endif

vec4 classify(float t) {
  vec4 c = g_tf_base;
  for (int i = 0; i < TF_SEGMENTS; ++i) c += g_tf_slope[i] * clamp((t - g_tf_seg[i].x) * g_tf_seg[i].y, 0.0, 1.0);
  return c;
}

float index_map(float t) {
  float f = g_idx_base;
  for (int i = 0; i < IDX_SEGMENTS; ++i) f += g_idx_ramp[i].z * clamp((t - g_idx_ramp[i].x) * g_idx_ramp[i].y, 0.0, 1.0);
  return f;
}

// Every value computed here is `precise`, so no step is reassociated or fused away.
void kahan_opd(float x) {
  precise float y = x - g_opd_c;
  precise float t = g_opd + y;
  precise float c = (t - g_opd) - y;
  g_opd_c = c;
  g_opd = t;
}

void kahan_dopd(float x) {
  precise float y = x - g_dopd_c;
  precise float t = g_dopd + y;
  precise float c = (t - g_dopd) - y;
  g_dopd_c = c;
  g_dopd = t;
}

// DVR compositing of one primary sample. `full` is a literal at each call site.
void composite(float v, float L, const bool full) {
#ifdef CH_DVR_COLOR
  const vec4 c = classify(v);
  float a = clamp(c.a, 0.0, 1.0);
#ifdef STEP_IS_REF
  if (!full) a = 1.0 - pow(1.0 - a, L * P.inv_extent.w);
#else
  a = 1.0 - pow(1.0 - a, L * P.inv_extent.w);
#endif
  g_acc.rgb += (1.0 - g_acc.a) * a * c.rgb;
  g_acc.a += (1.0 - g_acc.a) * a;
  if (g_acc.a >= P.norm.z) g_dvr_done = true;
#endif
}

// A segment inside both rays (or the only ray): primary sample at p, twin at p + shear.
// Returns true when nothing more along this ray can change any channel.
bool core_segment(vec3 p, float L, const bool full) {
#ifdef BRICK_AXIS
  // Each point is summed by the brick that owns it; a pair split by a cut is summed as two terms.
  const bool own_p = owned(p);
#ifdef CH_DOPD
  const bool own_s = owned(p + g_shear);
  if (own_p != own_s) {
    if (own_p) {
      const float v1 = density(p);
      const float f1 = index_map(v1);
#ifdef CH_OPD
      kahan_opd(f1 * L);
#endif
      kahan_dopd(f1 * L);
#ifdef CH_DVR_COLOR
      if (!g_dvr_done) composite(v1, L, full);
#endif
    } else {
      kahan_dopd(-index_map(density(p + g_shear)) * L);
    }
    return false;
  }
#endif
  if (!own_p) return false;
#endif
  const float v = density(p);
#ifdef BARE_SAMPLING
  g_acc += vec4(v, L, 0.0, 0.0);
  return false;
#else
#if defined(CH_OPD) || defined(CH_DOPD)
  const float f = index_map(v);
#endif
#ifdef CH_OPD
  kahan_opd(f * L);
#endif
#ifdef CH_DOPD
  kahan_dopd((f - index_map(density(p + g_shear))) * L);
#endif
#ifdef CH_DVR_COLOR
#if defined(CH_OPD) || defined(CH_DOPD)
  if (!g_dvr_done) composite(v, L, full);  // OPD goes on to the exit
  return false;
#else
  composite(v, L, full);
  return g_dvr_done;
#endif
#else
  return false;
#endif
#endif
}

#ifdef CH_DOPD
// A segment [a, b] where at most one ray may be inside: each ray's part sampled on its own.
// Ray parameters here are offsets from the union's entry `entry`.
void edge_segment(vec3 entry, vec3 dir, vec3 shear, float a, float b, float t0p, float t1p, float t0s, float t1s) {
  const float ap = max(a, t0p), bp = min(b, t1p);
#ifdef BRICK_AXIS
  if (bp > ap && owned(entry + (0.5 * (ap + bp)) * dir)) {
#else
  if (bp > ap) {
#endif
    const float L = bp - ap;
    const float v = density(entry + (0.5 * (ap + bp)) * dir);
    const float f = index_map(v);
#ifdef CH_OPD
    kahan_opd(f * L);
#endif
    kahan_dopd(f * L);
#ifdef CH_DVR_COLOR
    if (!g_dvr_done) composite(v, L, false);
#endif
  }
  const float as = max(a, t0s), bs = min(b, t1s);
#ifdef BRICK_AXIS
  if (bs > as && owned(entry + shear + (0.5 * (as + bs)) * dir))
#else
  if (bs > as)
#endif
    kahan_dopd(-index_map(density(entry + shear + (0.5 * (as + bs)) * dir)) * (bs - as));
}
#endif

#ifdef SLAB
// Clips [t0, t1] to the slab {p : |dot(p, n) - plane| <= half} (see scene/slicer.cpp).
bool clip_slab(real3 o, real3 d, vec4 s, real half_t, inout real t0, inout real t1) {
  const real dn = dot(d, real3(s.xyz)), on = dot(o, real3(s.xyz));
  if (abs(dn) < 1e-12) {
    if (abs(on - real(s.w)) > half_t) return false;
  } else {
    const real ta = (real(s.w) - half_t - on) / dn, tb = (real(s.w) + half_t - on) / dn;
    t0 = max(t0, min(ta, tb));
    t1 = min(t1, max(ta, tb));
  }
  return t1 > t0;
}
#ifdef RAY_SETUP_DOUBLE
bool clip_slab(dvec3 o, dvec3 d, dvec4 s, double half_t, inout double t0, inout double t1) {
  const double dn = dot(d, s.xyz), on = dot(o, s.xyz);
  if (abs(dn) < 1e-12) {
    if (abs(on - s.w) > half_t) return false;
  } else {
    const double ta = (s.w - half_t - on) / dn, tb = (s.w + half_t - on) / dn;
    t0 = max(t0, min(ta, tb));
    t1 = min(t1, max(ta, tb));
  }
  return t1 > t0;
}
#endif
#endif

#ifdef BRICK_AXIS
// The segments [ka, kb) of a ray (midpoints e + d (k + 1/2) step along the axis) that can lie in
// this brick, or have a twin there: a loop bound only -- ownership is decided per point.
void brick_segments(float e, float d, float step, float margin, int n, out int ka, out int kb) {
  ka = 0;
  kb = n;
  if (abs(d) < 1e-20) {
    if (e < P.brick.x - margin || e >= P.brick.y + margin) kb = 0;
    return;
  }
  float ta = (P.brick.x - margin - e) / d, tb = (P.brick.y + margin - e) / d;
  if (ta > tb) {
    const float x = ta;
    ta = tb;
    tb = x;
  }
  ka = int(clamp(floor(ta / step) - 1.0, 0.0, float(n)));
  kb = int(clamp(ceil(tb / step) + 1.0, 0.0, float(n)));
}
#endif

void main() {
  ivec2 px = ivec2(gl_GlobalInvocationID.xy) + P.region.xy;
  if (px.x >= P.region.z || px.y >= P.region.w) return;
  if (P.circle.w > 0.5 && distance(vec2(px) + 0.5, P.circle.xy) > P.circle.z) {
    // Outside a circular lens: nothing here is shown (the image was cleared), no ray is cast.
    return;
  }
#ifdef RAY_SETUP_DOUBLE
  const RayD ray = pixel_ray(dvec2(px) + 0.5, P.o64.xyz, P.o_dx64.xyz, P.o_dy64.xyz, P.d64.xyz, P.d_dx64.xyz, P.d_dy64.xyz);
  const dvec3 shear = P.shear64.xyz;
#else
  const Ray ray = pixel_ray(vec2(px) + 0.5, P.o.xyz, P.o_dx.xyz, P.o_dy.xyz, P.d.xyz, P.d_dx.xyz, P.d_dy.xyz);
  const vec3 shear = P.shear.xyz;
#endif
  const vec3 dir = vec3(ray.dir);
  g_shear = vec3(shear);
#ifdef SKIP_EMPTY
  cell_walk_setup(dir);
#endif
  g_tf_base = P.tf_base;
  for (int i = 0; i < TF_SEGMENTS; ++i) {
    g_tf_slope[i] = P.tf_slope[i];
    g_tf_seg[i] = P.tf_seg[i].xy;
  }
  g_idx_base = P.norm.w;
  g_opd = 0.0;
  g_opd_c = 0.0;
  g_dopd = 0.0;
  g_dopd_c = 0.0;
  for (int i = 0; i < IDX_SEGMENTS; ++i) g_idx_ramp[i] = P.idx_ramp[i].xyz;
#ifdef BRICK_AXIS
  {
    // Only the sweep of this ray's direction along the cut axis (see the header).
    const float dax = float(ray.dir[BRICK_AXIS]);
    if ((P.brick_sweep.x > 0.5 && !(dax >= 0.0)) || (P.brick_sweep.x < -0.5 && !(dax < 0.0))) return;
  }
#ifdef CH_DVR_COLOR
  g_acc = imageLoad(o_dvr, px);
  g_dvr_done = g_acc.a >= P.norm.z;
#endif
#ifdef CH_OPD
  g_opd = imageLoad(o_opd, px).r;
#endif
#ifdef CH_DOPD
  g_dopd = imageLoad(o_dopd, px).r;
#endif
#endif
  const float step = P.extent.w;
  const real3 extent = real3(P.extent.xyz);
#ifdef SLAB
#ifdef RAY_SETUP_DOUBLE
  const dvec4 slab = P.slab64;
#else
  const vec4 slab = P.slab;
#endif
#endif

  real t0p, t1p;
#ifdef SLAB
  const bool hit_p = intersect_box(ray, extent, t0p, t1p) && clip_slab(ray.origin, ray.dir, slab, real(P.slab_half.x), t0p, t1p);
#else
  const bool hit_p = intersect_box(ray, extent, t0p, t1p);
#endif
#ifdef CH_DOPD
  RayR twin = ray;
  twin.origin += shear;
  real t0s, t1s;
#ifdef SLAB
  const bool hit_s = intersect_box(twin, extent, t0s, t1s) && clip_slab(twin.origin, twin.dir, slab, real(P.slab_half.x), t0s, t1s);
#else
  const bool hit_s = intersect_box(twin, extent, t0s, t1s);
#endif
  if (!hit_p) { t0p = 1.0; t1p = 0.0; }
  if (!hit_s) { t0s = 1.0; t1s = 0.0; }
  if (hit_p || hit_s) {
    const real tu0 = min(hit_p ? t0p : t0s, hit_s ? t0s : t0p);
    const real tu1 = max(hit_p ? t1p : t1s, hit_s ? t1s : t1p);
    // The core both rays share; empty when they do not overlap.
    const real tc0 = hit_p && hit_s ? max(t0p, t0s) : tu1;
    const real tc1 = hit_p && hit_s ? max(tc0, min(t1p, t1s)) : tu1;
    // From here on, ray parameters are float offsets from tu0 (small numbers, full precision).
    const vec3 entry = vec3(ray.origin + ray.dir * tu0);
    const float c0 = float(tc0 - tu0), c1 = float(tc1 - tu0), u1 = float(tu1 - tu0);
    const float p0 = float(t0p - tu0), p1 = float(t1p - tu0), s0 = float(t0s - tu0), s1 = float(t1s - tu0);
    const vec3 shear_f = vec3(shear);
    // Head: [0, c0), one ray inside.
    for (float a = 0.0; a < c0; a += step) edge_segment(entry, dir, shear_f, a, min(a + step, c0), p0, p1, s0, s1);
    // Core: the primary's and the twin's samples at the same ray parameters.
    const float len = c1 - c0;
    const int n_full = int(floor(len / step));
    const float tail = len - float(n_full) * step;
    const vec3 core_entry = vec3(ray.origin + ray.dir * tc0);
    int ka = 0, kb = n_full;
#ifdef BRICK_AXIS
    brick_segments(core_entry[BRICK_AXIS], dir[BRICK_AXIS], step, abs(shear_f[BRICK_AXIS]) + step, n_full, ka, kb);
#endif
#ifdef SKIP_EMPTY
    occupied_segments(core_entry, dir, step, shear_f, ka, kb);
    for (int k = ka; k < kb; ++k) core_segment(core_entry + dir * ((float(k) + 0.5) * step), step, true);
#else
    for (int k = ka; k < kb; ++k) core_segment(core_entry + dir * ((float(k) + 0.5) * step), step, true);
#endif
    if (tail > 0.0) core_segment(core_entry + dir * (float(n_full) * step + 0.5 * tail), tail, false);
    // Tail: [c1, u1], one ray inside.
    for (float a = c1; a < u1; a += step) edge_segment(entry, dir, shear_f, a, min(a + step, u1), p0, p1, s0, s1);
  }
#else
  if (hit_p) {
    const float len = float(t1p - t0p);
    // Full segments first, then the one shorter tail segment outside the loop (a per-sample
    // "is this the last one" test costs ~20 % on lavapipe's SIMD lanes).
    const int n_full = int(floor(len / step));
    const float tail = len - float(n_full) * step;
    const vec3 entry = vec3(ray.origin + ray.dir * t0p);
    int ka = 0, kb = n_full;
#ifdef BRICK_AXIS
    brick_segments(entry[BRICK_AXIS], dir[BRICK_AXIS], step, step, n_full, ka, kb);
#endif
#if defined(BRICK_AXIS) && defined(CH_DVR_COLOR) && !defined(CH_OPD)
    bool done = g_dvr_done;  // an earlier brick already terminated the ray
#else
    bool done = false;
#endif
#ifdef SKIP_EMPTY
    occupied_segments(entry, dir, step, vec3(0.0), ka, kb);
    for (int k = ka; k < kb && !done; ++k)
      if (core_segment(entry + dir * ((float(k) + 0.5) * step), step, true)) done = true;
#else
    for (int k = ka; k < kb && !done; ++k)
      if (core_segment(entry + dir * ((float(k) + 0.5) * step), step, true)) done = true;
#endif
    if (!done && tail > 0.0) core_segment(entry + dir * (float(n_full) * step + 0.5 * tail), tail, false);
  }
#endif
#ifdef CH_DVR_COLOR
#ifdef BRICK_AXIS
  // Premultiplied colour and opacity until the sweep's last brick, which adds the background.
  imageStore(o_dvr, px, P.brick_sweep.y > 0.5 ? vec4(g_acc.rgb + (1.0 - g_acc.a) * P.background.rgb, g_acc.a) : g_acc);
#else
  imageStore(o_dvr, px, vec4(g_acc.rgb + (1.0 - g_acc.a) * P.background.rgb, g_acc.a));
#endif
#endif
#ifdef CH_OPD
  precise float opd = g_opd - g_opd_c;
  imageStore(o_opd, px, vec4(opd, 0.0, 0.0, 0.0));
#endif
#ifdef CH_DOPD
  precise float dopd = g_dopd - g_dopd_c;
  imageStore(o_dopd, px, vec4(dopd, 0.0, 0.0, 0.0));
#endif
}
