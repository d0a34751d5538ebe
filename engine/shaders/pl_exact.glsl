// The exact integrator for piecewise-linear channels (IFO_PL_EXACT; docs/numerics.md): the integral
// of m(f) along a chord [a, b], f the trilinear field the sampler interpolates (texel centres at
// i + 1/2, clamp to edge), m a map given as ramps  m(v) = base + sum_i dy_i clamp((v - v_i) k_i, 0, 1).
// Within one cell of the texel lattice f is a cubic in the chord's parameter (the product of three
// linear factors); the chord is cut where it crosses the lattice's planes (a 3D DDA), each piece's
// cubic is built from the cell's eight texels (texelFetch: no filter weights, so no device's weight
// precision enters), and each ramp's integral over the piece is closed-form between the points
// where f crosses the ramp's ends (monotone pieces between the roots of f', the crossings by
// safeguarded Newton). Only rounding remains, at any step.
//
// Included by ray_head.glsl after ifo_sample(); the generated glue (render/channel_program.cpp)
// defines, per channel, IFO_CH(piece)(vec3 d, float S) = the integral of its map over one piece and
// calls ifo_exact_walk through a per-channel copy (GLSL has no function pointers).

// The chord's current segment, world positions (set by ray_loop.glsl before each channel call).
vec3 g_seg_a, g_seg_b;

// Lattice coordinates of a world position: voxel i's centre at i (the sampler's coordinates
// minus one half), in the bound image (a brick's own along BRICK_AXIS).
vec3 ifo_lattice(vec3 p) { return ifo_texcoord(p) * vec3(textureSize(u_volume, 0)) - 0.5; }

float ifo_texel(ivec3 i, ivec3 hi) { return texelFetch(u_volume, clamp(i, ivec3(0), hi), 0).r * P.norm.x + P.norm.y; }

// The current piece: its cell's eight values (z = 0: v000 v100 v010 v110; z = 1: the same at z = 1)
// and the local coordinates u(s) = g_u0 + s g_du along it.
vec4 g_cell_lo, g_cell_hi;
vec3 g_u0, g_du;

// f at s on the current piece, interpolated as the sampler does (a convex combination of the
// corners: no cancellation, unlike the cubic's power form).
float ifo_f(float s) {
  const vec3 u = g_u0 + g_du * s;
  const vec4 z = mix(g_cell_lo, g_cell_hi, u.z);
  const vec2 y = mix(z.xy, z.zw, u.y);
  return mix(y.x, y.y, u.x);
}

float g_cell_min, g_cell_max;  // bounds of f on the current piece (its cell's extreme corners)

// Loads cell `cell` as the current piece's (its corners, their bounds, u along the piece).
void ifo_load_piece(ivec3 cell, vec3 u0, vec3 du) {
  const ivec3 hi = textureSize(u_volume, 0) - 1;
  g_cell_lo = vec4(ifo_texel(cell, hi), ifo_texel(cell + ivec3(1, 0, 0), hi), ifo_texel(cell + ivec3(0, 1, 0), hi),
                   ifo_texel(cell + ivec3(1, 1, 0), hi));
  g_cell_hi = vec4(ifo_texel(cell + ivec3(0, 0, 1), hi), ifo_texel(cell + ivec3(1, 0, 1), hi),
                   ifo_texel(cell + ivec3(0, 1, 1), hi), ifo_texel(cell + ivec3(1, 1, 1), hi));
  const vec4 lo4 = min(g_cell_lo, g_cell_hi), hi4 = max(g_cell_lo, g_cell_hi);
  g_cell_min = min(min(lo4.x, lo4.y), min(lo4.z, lo4.w));
  g_cell_max = max(max(hi4.x, hi4.y), max(hi4.z, hi4.w));
  g_u0 = u0;
  g_du = du;
}

// f' along the current piece as a quadratic (d.x + d.y s + d.z s^2): only where f may cross a
// ramp's end inside the piece (where it turns, and Newton's steps).
vec3 ifo_piece_slope() {
  // f = k0 + k1 x + k2 y + k3 z + k4 xy + k5 yz + k6 xz + k7 xyz in local coordinates, then along u(s).
  const float v000 = g_cell_lo.x, v100 = g_cell_lo.y, v010 = g_cell_lo.z, v110 = g_cell_lo.w;
  const float v001 = g_cell_hi.x, v101 = g_cell_hi.y, v011 = g_cell_hi.z, v111 = g_cell_hi.w;
  const float k1 = v100 - v000, k2 = v010 - v000, k3 = v001 - v000;
  const float k4 = v110 - v010 - v100 + v000, k5 = v011 - v001 - v010 + v000, k6 = v101 - v001 - v100 + v000;
  const float k7 = v111 - v011 - v101 - v110 + v100 + v001 + v010 - v000;
  const float x0 = g_u0.x, y0 = g_u0.y, z0 = g_u0.z, dx = g_du.x, dy = g_du.y, dz = g_du.z;
  const float c1 = k1 * dx + k2 * dy + k3 * dz + k4 * (x0 * dy + dx * y0) + k5 * (y0 * dz + dy * z0) +
                   k6 * (x0 * dz + dx * z0) + k7 * (dx * y0 * z0 + x0 * dy * z0 + x0 * y0 * dz);
  const float c2 = k4 * dx * dy + k5 * dy * dz + k6 * dx * dz + k7 * (dx * dy * z0 + dx * y0 * dz + x0 * dy * dz);
  const float c3 = k7 * dx * dy * dz;
  return vec3(c1, 2.0 * c2, 3.0 * c3);
}

// The integral of f over [a, b] on the current piece: Simpson's rule, exact for the cubic.
float ifo_f_int(float a, float b) { return (b - a) / 6.0 * (ifo_f(a) + 4.0 * ifo_f(0.5 * (a + b)) + ifo_f(b)); }

// Where f crosses `level` in [sa, sb], f monotone there and f(sa), f(sb) on either side: Newton
// inside the bracket while it at least halves |f - level|, else a bisection step (near a flat
// extremum Newton alone crawls: 8 steps of it missed a crossing by 6e-3).
float ifo_crossing(vec3 d, float sa, float sb, float fa, float fb, float level) {
  float lo = sa, hi = sb;
  const bool up = fb > fa;
  float s = sa + (sb - sa) * clamp((level - fa) / (fb - fa), 0.0, 1.0);
  float last = 3.0e38;
  for (int it = 0; it < 32; ++it) {
    const float f = ifo_f(s) - level;
    if (f == 0.0) return s;
    if ((f > 0.0) == up) hi = s; else lo = s;
    const float df = d.x + s * (d.y + s * d.z);
    float n = abs(df) > 0.0 ? s - f / df : 0.5 * (lo + hi);
    if (!(n >= lo && n <= hi) || abs(f) > 0.5 * last) n = 0.5 * (lo + hi);
    last = abs(f);
    if (n == s || hi - lo <= 1e-7 * max(abs(lo), abs(hi))) return n;  // converged to rounding
    s = n;
  }
  return s;
}

// The integral over [0, S] of clamp((f(s) - v0) k, 0, 1) on the current piece (f' = d): each
// monotone part of f cut where it crosses v0 and v1 = v0 + 1/k (a jump when k is huge: v1 = v0).
float ifo_ramp_integral(vec3 d, float S, float v0, float k) {
  const bool jump = k > 1.0e30;
  const float v1 = jump ? v0 : v0 + 1.0 / k;
  // The roots of f' = c.y + 2 c.z s + 3 c.w s^2 inside (0, S) split f into monotone pieces.
  float r1 = S, r2 = S;
  const float qa = d.z, qb = d.y, qc = d.x;
  if (abs(qa) > 1e-12 * (abs(qb) + abs(qc)) && qa != 0.0) {
    const float disc = qb * qb - 4.0 * qa * qc;
    if (disc > 0.0) {
      const float q = -0.5 * (qb + (qb >= 0.0 ? sqrt(disc) : -sqrt(disc)));
      float x1 = q / qa, x2 = q != 0.0 ? qc / q : S;
      if (x1 > x2) { const float t = x1; x1 = x2; x2 = t; }
      r1 = x1 > 0.0 && x1 < S ? x1 : S;
      r2 = x2 > 0.0 && x2 < S ? x2 : S;
      if (r1 > r2) { const float t = r1; r1 = r2; r2 = t; }
    }
  } else if (qb != 0.0) {
    const float x = -qc / qb;
    r1 = x > 0.0 && x < S ? x : S;
  }
  float total = 0.0;
  float sa = 0.0, fa = ifo_f(0.0);
  for (int piece = 0; piece < 3; ++piece) {
    const float sb = piece == 0 ? r1 : piece == 1 ? r2 : S;
    if (sb > sa) {
      const float fb = ifo_f(sb);
      const float lo = min(fa, fb), hi = max(fa, fb);
      if (lo >= v1) {
        total += sb - sa;
      } else if (hi > v0) {
        // Where the piece enters and leaves [v0, v1], in increasing s.
        float t0, t1;
        const bool up = fb >= fa;
        const float first = up ? v0 : v1, second = up ? v1 : v0;
        t0 = (up ? fa >= first : fa <= first) ? sa : ifo_crossing(d, sa, sb, fa, fb, first);
        t1 = (up ? fb <= second : fb >= second) ? sb : (jump ? t0 : ifo_crossing(d, sa, sb, fa, fb, second));
        if (!jump && t1 > t0) total += (ifo_f_int(t0, t1) - v0 * (t1 - t0)) * k;
        // Above v1: after t1 going up, before t0 going down.
        total += up ? sb - t1 : t0 - sa;
      }
      sa = sb;
      fa = fb;
    }
  }
  return total;
}
