// The automatic wavelength: lambda = span * (P_hi - P_lo) of a scalar image over a region, the
// method's rule of thumb being that the OPD range spans about lambda/4 (span = 4).
// One workgroup of 64 invocations: a strided min/max, then a 1024-bin histogram, the two bins the
// percentiles fall in read off its cumulative counts, then each of those bins histogrammed again in
// 1024 sub-bins: the percentiles to 1/1024^2 of the range, so a few extreme values (gold fiducials
// a hundred times the specimen's OPD) no longer squeeze P1..P99 into one or two bins.
// With SPECIMEN_MIDPOINT defined, the automatic phase's statistic instead: only pixels whose value is
// not 0 count (the specimen's: with the index map referenced to the medium, a ray through the medium
// alone has an OPD of exactly 0), and the output is the midpoint (P_lo + P_hi) / 2 of their range
// (0 when there are none).
// Bindings: 0 input image, 1 output (1x1 R32F), 15 Params. Include after `#version 450`.
layout(local_size_x = 8, local_size_y = 8) in;
layout(set = 0, binding = 0) uniform sampler2D in_value;
layout(set = 0, binding = 1, r32f) uniform writeonly image2D out_lambda;
layout(set = 0, binding = 15, std140) uniform Params {
  ivec4 region;  // pixel rectangle [x0, x1) x [y0, y1)
  vec4 cfg;      // x: lower percentile, y: upper percentile (fractions), z: span, w: pixel stride
  vec4 circle;   // a circular region: xy centre, z radius (pixels); w > 0.5 when in use
} P;

// Pixels of the region's rectangle outside a circular lens are not part of the lens.
bool in_region(ivec2 q) { return P.circle.w < 0.5 || distance(vec2(q) + 0.5, P.circle.xy) <= P.circle.z; }

// The i-th pixel of the strided walk over the region (w pixels a row): its value, unless a circular
// lens leaves it out.
bool strided_value(int i, int stride, int w, out float v) {
  const ivec2 q = P.region.xy + stride * ivec2(i % w, i / w);
  v = 0.0;
  if (!in_region(q)) return false;
  v = texelFetch(in_value, q, 0).r;
#ifdef SPECIMEN_MIDPOINT
  return v != 0.0;
#else
  return true;
#endif
}

const int BINS = 1024;
shared float s_lo[64], s_hi[64];
shared uint s_hist[BINS];
shared uint s_count[64];
shared int s_bin[2];
shared uint s_below[2];
shared float s_percentile[2];

void main() {
  const uint tid = gl_LocalInvocationIndex;
  const int stride = max(int(P.cfg.w), 1);
  const int w = (P.region.z - P.region.x + stride - 1) / stride, h = (P.region.w - P.region.y + stride - 1) / stride;
  const int n = max(w, 0) * max(h, 0);
  float lo = 3.0e38, hi = -3.0e38;
  uint count = 0u;
  for (int i = int(tid); i < n; i += 64) {
    float v;
    if (!strided_value(i, stride, w, v)) continue;
    lo = min(lo, v);
    hi = max(hi, v);
    ++count;
  }
  s_lo[tid] = lo;
  s_hi[tid] = hi;
  s_count[tid] = count;
  for (uint b = tid; b < BINS; b += 64) s_hist[b] = 0u;
  barrier();
  for (uint s = 32; s > 0; s >>= 1) {
    if (tid < s) {
      s_lo[tid] = min(s_lo[tid], s_lo[tid + s]);
      s_hi[tid] = max(s_hi[tid], s_hi[tid + s]);
      s_count[tid] += s_count[tid + s];
    }
    barrier();
  }
  const float vmin = s_lo[0], vmax = s_hi[0];
  const float scale = vmax > vmin ? float(BINS) / (vmax - vmin) : 0.0;
  for (int i = int(tid); i < n; i += 64) {
    float v;
    if (!strided_value(i, stride, w, v)) continue;
    atomicAdd(s_hist[min(int((v - vmin) * scale), BINS - 1)], 1u);
  }
  barrier();
  if (tid == 0u) {
    // The bins holding the two percentiles, and the counts below them.
    const float total = float(s_count[0]);
    const float target[2] = {P.cfg.x * total, P.cfg.y * total};
    uint cum = 0u;
    int found = 0;
    for (int b = 0; b < BINS && found < 2; ++b) {
      const uint next = cum + s_hist[b];
      while (found < 2 && float(next) >= target[found]) {
        s_bin[found] = b;
        s_below[found] = cum;
        ++found;
      }
      cum = next;
    }
    for (; found < 2; ++found) {
      s_bin[found] = BINS - 1;
      s_below[found] = cum;
    }
  }
  barrier();
  // Each percentile's bin again, in BINS sub-bins: lower percentile at its sub-bin's left edge,
  // upper at its right edge, as the single level took the bins'.
  for (int k = 0; k < 2; ++k) {
    for (uint b = tid; b < BINS; b += 64) s_hist[b] = 0u;
    barrier();
    const int bin = s_bin[k];
    const float edge = vmin + float(bin) / max(scale, 1e-30);
    const float sub = scale * float(BINS);
    for (int i = int(tid); i < n; i += 64) {
      float v;
      if (!strided_value(i, stride, w, v)) continue;
      if (min(int((v - vmin) * scale), BINS - 1) != bin) continue;
      atomicAdd(s_hist[clamp(int((v - edge) * sub), 0, BINS - 1)], 1u);
    }
    barrier();
    if (tid == 0u) {
      const float target = (k == 0 ? P.cfg.x : P.cfg.y) * float(s_count[0]);
      uint cum = s_below[k];
      int sb = BINS - 1;
      for (int b = 0; b < BINS; ++b) {
        cum += s_hist[b];
        if (float(cum) >= target) {
          sb = b;
          break;
        }
      }
      s_percentile[k] = k == 0 ? edge + float(sb) / max(sub, 1e-30) : min(edge + float(sb + 1) / max(sub, 1e-30), vmax);
    }
    barrier();
  }
#ifdef SPECIMEN_MIDPOINT
  if (tid == 0u) imageStore(out_lambda, ivec2(0), vec4(s_count[0] == 0u ? 0.0 : 0.5 * (s_percentile[0] + s_percentile[1]), 0.0, 0.0, 0.0));
  return;
#endif
  if (tid == 0u) {
    float lambda = P.cfg.z * (s_percentile[1] - s_percentile[0]);
    // No range at all (a constant or empty image): one length unit, so the phase stays defined.
    if (!(lambda > 0.0) || s_count[0] == 0u) lambda = 1.0;
    imageStore(out_lambda, ivec2(0), vec4(lambda, 0.0, 0.0, 0.0));
  }
}
