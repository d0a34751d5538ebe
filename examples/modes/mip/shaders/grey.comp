#version 450
// The largest value along each ray as a grey image.
layout(local_size_x = 8, local_size_y = 8) in;
layout(set = 0, binding = 0) uniform sampler2D in_max;
layout(set = 0, binding = 1, rgba32f) uniform writeonly image2D out_color;
void main() {
  const ivec2 px = ivec2(gl_GlobalInvocationID.xy);
  if (px.x >= IFO_WIDTH || px.y >= IFO_HEIGHT) return;
  imageStore(out_color, px, vec4(vec3(texelFetch(in_max, px, 0).r), 1.0));
}
