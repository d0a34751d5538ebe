#version 450
// @NAME@'s pass: its channel's mean value as a tinted grey. Bindings follow the pass interface (mode_abi.h):
// inputs first (sampler2D), then outputs (image2D), 14 the frame, 15 the Params block.
layout(local_size_x = 8, local_size_y = 8) in;
layout(set = 0, binding = 0) uniform sampler2D in_mean;
layout(set = 0, binding = 1, rgba32f) uniform writeonly image2D out_color;
layout(set = 0, binding = 15, std140) uniform Params { vec4 tint; } P;

void main() {
  const ivec2 px = ivec2(gl_GlobalInvocationID.xy);
  if (px.x >= IFO_OUT_WIDTH || px.y >= IFO_OUT_HEIGHT) return;
  imageStore(out_color, px, vec4(texelFetch(in_mean, px, 0).r * P.tint.rgb, 1.0));
}
