#version 450
// Automatic display ranges on the device (the viewer's contrast, FrameOutputs::auto_display_range):
// for image k of the composite (0 the context, then each lens), percentiles P_lo and P_hi of the
// luminance 0.2126 R + 0.7152 G + 0.0722 B over its region (a lens's circle or rectangle), every
// `stride`-th pixel each way. The rule is the PNG auto-contrast's (ui/session's apply_auto_contrast,
// on the CPU over every pixel); here over a subsample, with the percentile located in two histogram
// levels of 1024 bins each, so to 1/1024^2 of the image's luminance range. One workgroup an image.
// Output: texel (k, 0) of an RG32F image is image k's range (lo, hi); an image without a range (flat,
// or empty) keeps its mode's, which Params give.
layout(local_size_x = 64) in;

layout(binding = 0) uniform sampler2D image0;
layout(binding = 1) uniform sampler2D image1;
layout(binding = 2) uniform sampler2D image2;
layout(binding = 3) uniform sampler2D image3;
layout(binding = 4) uniform sampler2D image4;
layout(binding = 5) uniform sampler2D image5;
layout(binding = 6) uniform sampler2D image6;
layout(binding = 7) uniform sampler2D image7;
layout(binding = 8) uniform sampler2D image8;
layout(binding = 9, rg32f) uniform writeonly image2D ranges;

const int kImages = 9;  // the context and render::kMaxCompositeLenses lenses
const int REGION_FULL = 0, REGION_CIRCLE = 2;

layout(std430, binding = 15) readonly buffer RangeParams {
  vec4 cfg;                // x: lower percentile, y: upper (fractions), z: pixel stride
  vec4 region[kImages];    // x0, y0, x1, y1 (normalised)
  vec4 look[kImages];      // kind, unused, the mode's own lo, hi
} P;

vec3 texel(int k, ivec2 p) {
  switch (k) {
    case 0: return texelFetch(image0, p, 0).rgb;
    case 1: return texelFetch(image1, p, 0).rgb;
    case 2: return texelFetch(image2, p, 0).rgb;
    case 3: return texelFetch(image3, p, 0).rgb;
    case 4: return texelFetch(image4, p, 0).rgb;
    case 5: return texelFetch(image5, p, 0).rgb;
    case 6: return texelFetch(image6, p, 0).rgb;
    case 7: return texelFetch(image7, p, 0).rgb;
    default: return texelFetch(image8, p, 0).rgb;
  }
}

const int BINS = 1024;
shared float s_lo[64], s_hi[64];
shared uint s_count[64];
shared uint s_hist[2 * BINS];
shared int s_bin[2];
shared uint s_below[2];

// The i-th pixel of the strided walk over image k's region's bounding box: its luminance, unless it
// lies outside a circular or rectangular lens.
bool sample_at(int k, int i, ivec4 box, int stride, int w, out float v) {
  const ivec2 q = box.xy + stride * ivec2(i % w, i / w);
  v = 0.0;
  const int kind = int(P.look[k].x);
  if (kind != REGION_FULL) {
    const vec4 g = P.region[k];
    const vec2 size = vec2(textureSize(image0, 0));
    const vec2 c = vec2(q) + 0.5, lo = g.xy * size, hi = g.zw * size;
    if (kind == REGION_CIRCLE) {
      if (length(c - 0.5 * (lo + hi)) > 0.5 * (hi.y - lo.y)) return false;
    } else if (any(lessThan(c, lo)) || any(greaterThan(c, hi))) {
      return false;
    }
  }
  const vec3 t = texel(k, q);
  v = 0.2126 * t.r + 0.7152 * t.g + 0.0722 * t.b;
  return true;
}

void main() {
  const int k = int(gl_WorkGroupID.x);
  const uint tid = gl_LocalInvocationIndex;
  const ivec2 size = textureSize(image0, 0);
  ivec4 box = ivec4(0, 0, size);
  if (int(P.look[k].x) != REGION_FULL)
    box = ivec4(clamp(ivec2(floor(P.region[k].xy * vec2(size))), ivec2(0), size),
                clamp(ivec2(ceil(P.region[k].zw * vec2(size))), ivec2(0), size));
  const int stride = max(int(P.cfg.z), 1);
  const int w = max((box.z - box.x + stride - 1) / stride, 0), h = max((box.w - box.y + stride - 1) / stride, 0);
  const int n = w * h;
  float lo = 3.0e38, hi = -3.0e38;
  uint count = 0u;
  for (int i = int(tid); i < n; i += 64) {
    float v;
    if (!sample_at(k, i, box, stride, w, v)) continue;
    lo = min(lo, v);
    hi = max(hi, v);
    ++count;
  }
  s_lo[tid] = lo;
  s_hi[tid] = hi;
  s_count[tid] = count;
  for (uint b = tid; b < 2 * BINS; b += 64) s_hist[b] = 0u;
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
  const uint total = s_count[0];
  if (total == 0u || !(vmax > vmin)) {
    // (flat or empty: the mode's own range)
    if (tid == 0u) imageStore(ranges, ivec2(k, 0), vec4(P.look[k].zw, 0.0, 0.0));
    return;
  }
  const float scale = float(BINS) / (vmax - vmin);
  for (int i = int(tid); i < n; i += 64) {
    float v;
    if (sample_at(k, i, box, stride, w, v)) atomicAdd(s_hist[min(int((v - vmin) * scale), BINS - 1)], 1u);
  }
  barrier();
  // The rank of each percentile as the CPU rule takes it (the element at floor(p n) of the sorted
  // values), the bin that holds it, and the count below that bin.
  const uint rank[2] = {min(total - 1u, uint(P.cfg.x * float(total))), min(total - 1u, uint(P.cfg.y * float(total)))};
  if (tid == 0u) {
    uint cum = 0u;
    int found = 0;
    for (int b = 0; b < BINS && found < 2; ++b) {
      const uint next = cum + s_hist[b];
      while (found < 2 && rank[found] < next) {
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
  const int bins[2] = {s_bin[0], s_bin[1]};
  for (uint b = tid; b < 2 * BINS; b += 64) s_hist[b] = 0u;
  barrier();
  const float bin_width = (vmax - vmin) / float(BINS), sub = float(BINS) / bin_width;
  for (int i = int(tid); i < n; i += 64) {
    float v;
    if (!sample_at(k, i, box, stride, w, v)) continue;
    const int bin = min(int((v - vmin) * scale), BINS - 1);
    for (int j = 0; j < 2; ++j)
      if (bin == bins[j])
        atomicAdd(s_hist[j * BINS + clamp(int((v - (vmin + float(bin) * bin_width)) * sub), 0, BINS - 1)], 1u);
  }
  barrier();
  if (tid != 0u) return;
  float p[2];
  for (int j = 0; j < 2; ++j) {
    uint cum = s_below[j];
    int sb = BINS - 1;
    for (int b = 0; b < BINS; ++b) {
      cum += s_hist[j * BINS + b];
      if (rank[j] < cum) {
        sb = b;
        break;
      }
    }
    // (the sub-bin's centre: within half a sub-bin, 1/2048^2 of the range, of the value itself)
    p[j] = clamp(vmin + float(bins[j]) * bin_width + (float(sb) + 0.5) / sub, vmin, vmax);
  }
  imageStore(ranges, ivec2(k, 0), p[1] > p[0] ? vec4(p[0], p[1], 0.0, 0.0) : vec4(P.look[k].zw, 0.0, 0.0));
}
