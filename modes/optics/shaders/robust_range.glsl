// The automatic wavelength and the automatic phase's statistic, over a scalar image in a region,
// in one pass that reads the image 2 + K times for K statistics (it was 4 a statistic and a pass
// each: eight reads of the OPD when both are on):
// - WANT_LAMBDA: lambda = span * (P_hi - P_lo) over every pixel, the method's rule of thumb being
//   that the OPD range spans about lambda/4 (span = 4).
// - WANT_MIDPOINT: the midpoint (P_lo + P_hi) / 2 over the pixels whose value is not 0 (the
//   specimen's: with the index map referenced to the medium, a ray through the medium alone has an
//   OPD of exactly 0), 0 when there are none.
// One workgroup of 64 invocations: a strided min/max, a 1024-bin histogram, the two bins the
// percentiles fall in read off its cumulative counts, then (a read a statistic) each of those bins
// histogrammed again in 1024 sub-bins: the percentiles to 1/1024^2 of the range, so a few extreme
// values (gold fiducials a hundred times the specimen's OPD) do not squeeze P1..P99 into one or two
// bins. Shared memory: 2 x 1024 counters (8 KB) at most, within every device's 16 KB minimum.
// Bindings: 0 input image; then 1x1 R32F outputs in this order: lambda (WANT_LAMBDA), midpoint
// (WANT_MIDPOINT); 15 Params. Include after `#version 450`.
layout(local_size_x = 8, local_size_y = 8) in;
layout(set = 0, binding = 0) uniform sampler2D in_value;
#ifdef WANT_LAMBDA
layout(set = 0, binding = 1, r32f) uniform writeonly image2D out_lambda;
const int K_LAMBDA = 0;
#define FIRST_MIDPOINT 1
#else
#define FIRST_MIDPOINT 0
#endif
#if defined(WANT_MIDPOINT) && FIRST_MIDPOINT == 1
layout(set = 0, binding = 2, r32f) uniform writeonly image2D out_midpoint;
#elif defined(WANT_MIDPOINT)
layout(set = 0, binding = 1, r32f) uniform writeonly image2D out_midpoint;
#endif
#ifdef WANT_MIDPOINT
const int K_MIDPOINT = FIRST_MIDPOINT;
const int K = FIRST_MIDPOINT + 1;
#else
const int K = 1;
#endif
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
  return true;
}

// Whether a value in the region counts for statistic k.
bool counts(int k, float v) {
#ifdef WANT_MIDPOINT
  if (k == K_MIDPOINT) return v != 0.0;
#endif
  return true;
}

const int BINS = 1024;
shared float s_lo[K][64], s_hi[K][64];
shared uint s_count[K][64];
shared uint s_hist[2 * BINS];  // a statistic's histograms: K of the first level, or its two percentiles' sub-bins
shared int s_bin[K][2];
shared uint s_below[K][2];
shared float s_percentile[K][2];

void main() {
  const uint tid = gl_LocalInvocationIndex;
  const int stride = max(int(P.cfg.w), 1);
  const int w = (P.region.z - P.region.x + stride - 1) / stride, h = (P.region.w - P.region.y + stride - 1) / stride;
  const int n = max(w, 0) * max(h, 0);
  float lo[K], hi[K];
  uint count[K];
  for (int k = 0; k < K; ++k) {
    lo[k] = 3.0e38;
    hi[k] = -3.0e38;
    count[k] = 0u;
  }
  for (int i = int(tid); i < n; i += 64) {
    float v;
    if (!strided_value(i, stride, w, v)) continue;
    for (int k = 0; k < K; ++k)
      if (counts(k, v)) {
        lo[k] = min(lo[k], v);
        hi[k] = max(hi[k], v);
        ++count[k];
      }
  }
  for (int k = 0; k < K; ++k) {
    s_lo[k][tid] = lo[k];
    s_hi[k][tid] = hi[k];
    s_count[k][tid] = count[k];
  }
  for (uint b = tid; b < 2 * BINS; b += 64) s_hist[b] = 0u;
  barrier();
  for (uint s = 32; s > 0; s >>= 1) {
    if (tid < s)
      for (int k = 0; k < K; ++k) {
        s_lo[k][tid] = min(s_lo[k][tid], s_lo[k][tid + s]);
        s_hi[k][tid] = max(s_hi[k][tid], s_hi[k][tid + s]);
        s_count[k][tid] += s_count[k][tid + s];
      }
    barrier();
  }
  float vmin[K], vmax[K], scale[K];
  for (int k = 0; k < K; ++k) {
    vmin[k] = s_lo[k][0];
    vmax[k] = s_hi[k][0];
    scale[k] = vmax[k] > vmin[k] ? float(BINS) / (vmax[k] - vmin[k]) : 0.0;
  }
  for (int i = int(tid); i < n; i += 64) {
    float v;
    if (!strided_value(i, stride, w, v)) continue;
    for (int k = 0; k < K; ++k)
      if (counts(k, v)) atomicAdd(s_hist[k * BINS + min(int((v - vmin[k]) * scale[k]), BINS - 1)], 1u);
  }
  barrier();
  if (tid < uint(K)) {
    // The bins holding statistic k's two percentiles, and the counts below them.
    const int k = int(tid);
    const float total = float(s_count[k][0]);
    const float target[2] = {P.cfg.x * total, P.cfg.y * total};
    uint cum = 0u;
    int found = 0;
    for (int b = 0; b < BINS && found < 2; ++b) {
      const uint next = cum + s_hist[k * BINS + b];
      while (found < 2 && float(next) >= target[found]) {
        s_bin[k][found] = b;
        s_below[k][found] = cum;
        ++found;
      }
      cum = next;
    }
    for (; found < 2; ++found) {
      s_bin[k][found] = BINS - 1;
      s_below[k][found] = cum;
    }
  }
  barrier();
  // Each statistic's two percentile bins again, in BINS sub-bins each (s_hist[j * BINS ...] for
  // percentile j): the lower percentile at its sub-bin's left edge, the upper at its right edge, as
  // the single level took the bins'.
  for (int k = 0; k < K; ++k) {
    for (uint b = tid; b < 2 * BINS; b += 64) s_hist[b] = 0u;
    barrier();
    const int bins[2] = {s_bin[k][0], s_bin[k][1]};
    const float sub = scale[k] * float(BINS);
    float edge[2];
    for (int j = 0; j < 2; ++j) edge[j] = vmin[k] + float(bins[j]) / max(scale[k], 1e-30);
    for (int i = int(tid); i < n; i += 64) {
      float v;
      if (!strided_value(i, stride, w, v) || !counts(k, v)) continue;
      const int bin = min(int((v - vmin[k]) * scale[k]), BINS - 1);
      for (int j = 0; j < 2; ++j)
        if (bin == bins[j]) atomicAdd(s_hist[j * BINS + clamp(int((v - edge[j]) * sub), 0, BINS - 1)], 1u);
    }
    barrier();
    if (tid < 2u) {
      const int j = int(tid);
      const float target = (j == 0 ? P.cfg.x : P.cfg.y) * float(s_count[k][0]);
      uint cum = s_below[k][j];
      int sb = BINS - 1;
      for (int b = 0; b < BINS; ++b) {
        cum += s_hist[j * BINS + b];
        if (float(cum) >= target) {
          sb = b;
          break;
        }
      }
      s_percentile[k][j] = j == 0 ? edge[j] + float(sb) / max(sub, 1e-30)
                                  : min(edge[j] + float(sb + 1) / max(sub, 1e-30), vmax[k]);
    }
    barrier();
  }
  if (tid != 0u) return;
#ifdef WANT_LAMBDA
  float lambda = P.cfg.z * (s_percentile[K_LAMBDA][1] - s_percentile[K_LAMBDA][0]);
  // No range at all (a constant or empty image): one length unit, so the phase stays defined.
  if (!(lambda > 0.0) || s_count[K_LAMBDA][0] == 0u) lambda = 1.0;
  imageStore(out_lambda, ivec2(0), vec4(lambda, 0.0, 0.0, 0.0));
#endif
#ifdef WANT_MIDPOINT
  const float mid = s_count[K_MIDPOINT][0] == 0u ? 0.0 : 0.5 * (s_percentile[K_MIDPOINT][0] + s_percentile[K_MIDPOINT][1]);
  imageStore(out_midpoint, ivec2(0), vec4(mid, 0.0, 0.0, 0.0));
#endif
}
