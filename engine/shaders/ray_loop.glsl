// The fused ray loop, second half (ray_head.glsl and the generated channel glue come first). One
// dispatch over a screen region computes every channel the modes declared for it, so a volume
// sample is read once whatever number of channels use it. The engine knows no channel: each one's
// hooks say what a sample contributes, its combine operator how contributions add up (the glue).
//
// Discrete model (the CPU references in engine/optics implement the same, or the exact integral):
//   a ray's interval inside the box is cut into segments of length `step` plus one shorter tail;
//   each segment is sampled once at its midpoint (trilinear, texel centres at i + 1/2) and every
//   channel gets the sample with the segment's length. The ray stops early only when every channel
//   may stop (IFO_CAN_TERMINATE: all "over" channels at the termination alpha); otherwise it goes on
//   to the exit and finished "over" channels stop compositing.
//   With a twin channel (IFO_TWIN), the interval both rays share is the "core" (same midpoints, one
//   segment grid, so a twin channel's per-sample difference is taken at identical ray parameters);
//   where only one ray is inside the box, each ray's part of a segment is sampled at its own
//   midpoint and length (ifo_primary / ifo_twin).
//
// Specialisation (defines, one cached pipeline per variant):
//   IFO_CHANNELS   number of channels; the glue's hooks unroll over them
//   SLAB           the specimen slicer: only the slab between two parallel planes is integrated
//   RAY_SETUP_DOUBLE  per-ray setup (ray, box interval, entry point) in double (shaderFloat64)
//   BARE_SAMPLING  benchmark ceiling: sample along the same rays and do nothing else
//   SKIP_EMPTY     empty-space skipping: cells of the occupancy grid (8 voxels a side, the brick
//                  layout's cells) where no channel of this cast can add anything (each channel's
//                  empty map is zero over the cell's value range, evaluated on the host) are stepped
//                  over in front of and behind the occupied part of each ray, a cube of such cells
//                  at a time (the cast's distance field), segment grid unchanged: skipped samples
//                  would have added exactly nothing.
//   BRICK_AXIS     a bricked volume (render/volume_texture.hpp): this dispatch reads one brick, cut
//                  across axis BRICK_AXIS, and adds the samples the brick owns to the state the
//                  earlier bricks left in the output images. Every dispatch walks the same global
//                  segment grid (same midpoints, same lengths), and each sample point -- primary and
//                  twin separately -- is owned by exactly one brick, so the sums are the single
//                  image's. A ray meets the bricks in index order or its reverse: the renderer sweeps
//                  them both ways when rays of both directions exist, and a pixel joins only the
//                  sweep of its own direction, so "over" compositing (and its termination) stays
//                  front to back. The sweep's last dispatch writes the channels' stored values.
#ifdef SKIP_EMPTY
// One byte a cell, four to a word, x fastest: this cast's distance field (render/occupancy.hpp,
// empty_distance: 0 where a channel of the cast can add something, d where every cell within d - 1
// is empty), a section from byte P.cell_dims.w. A buffer load is far cheaper on lavapipe than an
// image fetch (measured: a cell step through a 3D R8_UINT image cost about two trilinear samples).
layout(set = 0, binding = 6, std430) readonly buffer Occupancy { uint occupancy[]; };
#endif
#ifdef SKIP_EMPTY
ivec3 cell_of(vec3 p) { return clamp(ivec3(floor(p * P.cells.xyz)), ivec3(0), P.cell_dims.xyz - 1); }

uint cell_distance(ivec3 c) {
  const uint i = uint(P.cell_dims.w) + uint(c.x + P.cell_dims.x * (c.y + P.cell_dims.y * c.z));
  return (occupancy[i >> 2] >> ((i & 3u) * 8u)) & 255u;
}

// Per ray: 1 / dir (huge along axes the ray runs parallel to) and which face it leaves by.
vec3 g_inv_dir;
vec3 g_exit_side;  // 1 where dir > 0 (the cell's upper face), 0 otherwise

void cell_walk_setup(vec3 dir) {
  for (int a = 0; a < 3; ++a) g_inv_dir[a] = abs(dir[a]) > 1e-12 ? 1.0 / dir[a] : 3.0e38;
  g_exit_side = vec3(greaterThan(dir, vec3(0.0)));
}

// Ray parameter (from `origin`) where the ray leaves the cube of cells within r of cell c.
float cell_exit(ivec3 c, float r, vec3 origin, vec3 dir) {
  const vec3 face = (vec3(c) + g_exit_side + (2.0 * g_exit_side - 1.0) * r) / P.cells.xyz;
  const vec3 t = (face - origin) * g_inv_dir;
  return min(min(abs(g_inv_dir.x) < 1e38 ? t.x : 3.0e38, abs(g_inv_dir.y) < 1e38 ? t.y : 3.0e38),
             abs(g_inv_dir.z) < 1e38 ? t.z : 3.0e38);
}

// Ray parameter (from `origin`) where the ray enters the cube of cells within r of cell c.
float cell_entry(ivec3 c, float r, vec3 origin, vec3 dir) {
  const vec3 face = (vec3(c) + (1.0 - g_exit_side) - (2.0 * g_exit_side - 1.0) * r) / P.cells.xyz;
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
// step per cube of empty cells around the current one (the distance field) and no sample. Skipping
// inside the occupied span was measured slower twice (per-cell checks in the sample loop: lavapipe
// runs a masked-off sample anyway, a skip step cost about three samples; alternating skip and
// sample loops: the SIMD lanes wait for each other, 66 against 47 ms on the VTK peer's scene).
void occupied_segments(vec3 origin, vec3 dir, float step, vec3 shift, inout int ka, inout int kb) {
  int k = ka;
  while (k < kb) {
    const vec3 p = origin + dir * ((float(k) + 0.5) * step);
    const ivec3 c = cell_of(p), d = cell_of(p + shift);
    const uint rc = cell_distance(c), rd = cell_distance(d);
    if (rc == 0u || rd == 0u) break;
    k = next_segment(k, min(cell_exit(c, float(rc - 1u), origin, dir), cell_exit(d, float(rd - 1u), origin + shift, dir)), step);
  }
  ka = min(k, kb);
  k = kb - 1;
  while (k >= ka) {
    const vec3 p = origin + dir * ((float(k) + 0.5) * step);
    const ivec3 c = cell_of(p), d = cell_of(p + shift);
    const uint rc = cell_distance(c), rd = cell_distance(d);
    if (rc == 0u || rd == 0u) break;
    k = prev_segment(k, max(cell_entry(c, float(rc - 1u), origin, dir), cell_entry(d, float(rd - 1u), origin + shift, dir)), step);
  }
  kb = max(k + 1, ka);
}
#endif

#ifdef BRICK_AXIS
bool owned(vec3 p) { return p[BRICK_AXIS] >= P.brick.x && p[BRICK_AXIS] < P.brick.y; }
#endif

// A segment inside both rays (or the only ray): primary sample at p, twin at p + shear.
// Returns true when nothing more along this ray can change any channel.
bool core_segment(vec3 p, float L, const bool full) {
#ifdef BRICK_AXIS
  // Each point is summed by the brick that owns it; a pair split by a cut is summed as two terms.
  const bool own_p = owned(p);
#ifdef IFO_TWIN
  const bool own_s = owned(p + g_shear);
  if (own_p != own_s) {
    if (own_p) {
      ifo_primary(ifo_sample(p), p, L, full);
    } else {
      IFO_SEG(g_seg_a + g_shear, g_seg_b + g_shear);
      ifo_twin(ifo_sample(p + g_shear), p + g_shear, L);
    }
    return false;
  }
#endif
  if (!own_p) return false;
#endif
  const float v = ifo_sample(p);
#ifdef BARE_SAMPLING
  g_bare += vec2(v, L);
  return false;
#else
#ifdef IFO_TWIN
  ifo_pair(v, ifo_sample(p + g_shear), p, L, full);
  return false;
#else
  return ifo_primary(v, p, L, full);
#endif
#endif
}

#ifdef IFO_TWIN
// A segment [a, b] where at most one ray may be inside: each ray's part sampled on its own.
// Ray parameters here are offsets from the union's entry `entry`.
void edge_segment(vec3 entry, vec3 dir, vec3 shear, float a, float b, float t0p, float t1p, float t0s, float t1s) {
  const float ap = max(a, t0p), bp = min(b, t1p);
  const vec3 pp = entry + (0.5 * (ap + bp)) * dir;
#ifdef BRICK_AXIS
  if (bp > ap && owned(pp))
#else
  if (bp > ap)
#endif
  {
    IFO_SEG(entry + ap * dir, entry + bp * dir);
    ifo_primary(ifo_sample(pp), pp, bp - ap, false);
  }
  const float as = max(a, t0s), bs = min(b, t1s);
  const vec3 ps = entry + shear + (0.5 * (as + bs)) * dir;
#ifdef BRICK_AXIS
  if (bs > as && owned(ps))
#else
  if (bs > as)
#endif
  {
    IFO_SEG(entry + shear + as * dir, entry + shear + bs * dir);
    ifo_twin(ifo_sample(ps), ps, bs - as);
  }
}
#endif

#ifdef SLAB
// Clips [t0, t1] to the slab {p : |dot(p, n) - plane| <= half} (see scene/slicer.cpp), in the ray
// setup's precision (ray_head.glsl's real types: the slab's double words with RAY_SETUP_DOUBLE).
bool clip_slab(real3 o, real3 d, real4 s, real half_t, inout real t0, inout real t1) {
  const real dn = dot(d, s.xyz), on = dot(o, s.xyz);
  if (abs(dn) < 1e-12) {
    if (abs(on - s.w) > half_t) return false;
  } else {
    const real ta = (s.w - half_t - on) / dn, tb = (s.w + half_t - on) / dn;
    t0 = max(t0, min(ta, tb));
    t1 = min(t1, max(ta, tb));
  }
  return t1 > t0;
}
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
  ifo_begin();
#ifdef BRICK_AXIS
  if (P.brick_sweep.w > 0.5) {
    ifo_load(px);
    ifo_end(px, true);
    return;
  }
#endif
  if (P.brick_sweep.z > 0.5) {
    ifo_end(px, true);  // a pixel no ray of the box reaches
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
  g_ray_dir = dir;
#ifdef SKIP_EMPTY
  cell_walk_setup(dir);
#endif
#ifdef BRICK_AXIS
  {
    // Only the sweep of this ray's direction along the cut axis (see the header).
    const float dax = float(ray.dir[BRICK_AXIS]);
    if ((P.brick_sweep.x > 0.5 && !(dax >= 0.0)) || (P.brick_sweep.x < -0.5 && !(dax < 0.0))) return;
  }
  ifo_load(px);
#endif
  const float step = P.extent.w;
  const real3 extent = real3(P.extent.xyz);
#ifdef SLAB
#ifdef RAY_SETUP_DOUBLE
  const real4 slab = P.slab64;
#else
  const real4 slab = P.slab;
#endif
#endif

  real t0p, t1p;
#ifdef SLAB
  const bool hit_p = intersect_box(ray, extent, t0p, t1p) && clip_slab(ray.origin, ray.dir, slab, real(P.slab_half.x), t0p, t1p);
#else
  const bool hit_p = intersect_box(ray, extent, t0p, t1p);
#endif
#ifdef IFO_TWIN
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
    g_shear = shear_f;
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
#endif
    for (int k = ka; k < kb; ++k) {
      IFO_SEG(core_entry + dir * (float(k) * step), core_entry + dir * (float(k + 1) * step));
      core_segment(core_entry + dir * ((float(k) + 0.5) * step), step, true);
    }
    if (tail > 0.0) {
      IFO_SEG(core_entry + dir * (float(n_full) * step), core_entry + dir * (float(n_full) * step + tail));
      core_segment(core_entry + dir * (float(n_full) * step + 0.5 * tail), tail, false);
    }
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
#if defined(BRICK_AXIS) && defined(IFO_CAN_TERMINATE)
    bool done = ifo_done();  // an earlier brick already terminated the ray
#else
    bool done = false;
#endif
#ifdef SKIP_EMPTY
    occupied_segments(entry, dir, step, vec3(0.0), ka, kb);
#endif
    for (int k = ka; k < kb && !done; ++k) {
      IFO_SEG(entry + dir * (float(k) * step), entry + dir * (float(k + 1) * step));
      if (core_segment(entry + dir * ((float(k) + 0.5) * step), step, true)) done = true;
    }
    if (!done && tail > 0.0) {
      IFO_SEG(entry + dir * (float(n_full) * step), entry + dir * (float(n_full) * step + tail));
      core_segment(entry + dir * (float(n_full) * step + 0.5 * tail), tail, false);
    }
  }
#endif
#ifdef BRICK_AXIS
  ifo_end(px, P.brick_sweep.y > 0.5);  // the state until the sweep's last brick, then the stored values
#else
  ifo_end(px, true);
#endif
}
