#version 450
// The method's own DIC form, kept for comparison: the neighbour difference of the OPD image,
//   dOPD(x) = OPD(x) - OPD(x + s),  s the shear in pixels (bilinear between pixel centres).
// It differences two large, nearly equal numbers and ties the shear to the pixel grid; the
// sheared-pair channel integrates the per-sample difference instead.
layout(local_size_x = 8, local_size_y = 8) in;
layout(set = 0, binding = 0) uniform sampler2D in_opd;
layout(set = 0, binding = 1, r32f) uniform writeonly image2D out_dopd;
layout(set = 0, binding = 15, std140) uniform Params {
  vec4 shear_px;  // xy: shear along image x (right) and y (down), pixels
  ivec4 region;
} P;

float opd_at(ivec2 q) { return texelFetch(in_opd, clamp(q, P.region.xy, P.region.zw - 1), 0).r; }

void main() {
  const ivec2 px = ivec2(gl_GlobalInvocationID.xy);
  if (px.x >= IFO_OUT_WIDTH || px.y >= IFO_OUT_HEIGHT) return;
  const vec2 q = vec2(px) + P.shear_px.xy;
  const ivec2 q0 = ivec2(floor(q));
  const vec2 w = q - vec2(q0);
  const float shifted = mix(mix(opd_at(q0), opd_at(q0 + ivec2(1, 0)), w.x),
                            mix(opd_at(q0 + ivec2(0, 1)), opd_at(q0 + ivec2(1, 1)), w.x), w.y);
  imageStore(out_dopd, px, vec4(opd_at(px) - shifted, 0.0, 0.0, 0.0));
}
