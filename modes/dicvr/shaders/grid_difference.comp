#version 450
// DICVR's twin on the pixel grid. In an orthographic frame whose shear is a whole number k of pixel
// steps, the twin ray of pixel p is pixel p + k's own ray, so
//   dOPD(p) = OPD(p) - OPD(p + k)
// from the compensated OPD image (both words; the difference is formed exactly as two words), and
// where p + k leaves the region, the sheared pair of rays cast over that band. No second sample a
// step: the twin costs one subtraction a pixel.
// Bindings: 0 the OPD (RGBA32F: x the value, y its remainder), 1 and 2 the sheared-pair dOPD over the
// bands where p.x + k.x, p.y + k.y leave the region (the OPD again when there is no such band),
// 3 the output (RGBA32F: x + y is the dOPD), 15 Params.
layout(local_size_x = 8, local_size_y = 8) in;
layout(set = 0, binding = 0) uniform sampler2D in_opd;
layout(set = 0, binding = 1) uniform sampler2D in_band_x;
layout(set = 0, binding = 2) uniform sampler2D in_band_y;
layout(set = 0, binding = 3, rgba32f) uniform writeonly image2D out_dopd;
layout(set = 0, binding = 15, std140) uniform Params {
  ivec4 k;       // xy: the shear in whole pixels (image x right, y down)
  ivec4 region;  // pixel rectangle [x0, x1) x [y0, y1)
} P;

void main() {
  const ivec2 px = ivec2(gl_GlobalInvocationID.xy);
  if (px.x >= IFO_OUT_WIDTH || px.y >= IFO_OUT_HEIGHT) return;
  if (any(lessThan(px, P.region.xy)) || any(greaterThanEqual(px, P.region.zw))) {
    imageStore(out_dopd, px, vec4(0.0));
    return;
  }
  const ivec2 q = px + P.k.xy;
  if (q.x < P.region.x || q.x >= P.region.z) {
    imageStore(out_dopd, px, vec4(texelFetch(in_band_x, px, 0).rg, 0.0, 0.0));
    return;
  }
  if (q.y < P.region.y || q.y >= P.region.w) {
    imageStore(out_dopd, px, vec4(texelFetch(in_band_y, px, 0).rg, 0.0, 0.0));
    return;
  }
  const vec2 a = texelFetch(in_opd, px, 0).rg, b = texelFetch(in_opd, q, 0).rg;
  // Knuth's two-sum of a.x and -b.x: s + e is their difference exactly.
  precise float s = a.x - b.x;
  precise float bv = s - a.x;
  precise float e = (a.x - (s - bv)) + (-b.x - bv);
  imageStore(out_dopd, px, vec4(s, e + (a.y - b.y), 0.0, 0.0));
}
