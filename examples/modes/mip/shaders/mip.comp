#version 450
#extension GL_GOOGLE_include_directive : require
#include "ifo_frame.glsl"
layout(local_size_x = 8, local_size_y = 8) in;
layout(set = 0, binding = 0) uniform sampler3D volume;
layout(set = 0, binding = 1, rgba32f) uniform writeonly image2D out_color;
layout(set = 0, binding = 2, r32f) uniform writeonly image2D out_max;
layout(set = 0, binding = 15, std140) uniform Params { vec4 step; } P;  // x: step, length units

void main() {
  const ivec2 px = ivec2(gl_GlobalInvocationID.xy);
  if (px.x >= IFO_OUT_WIDTH || px.y >= IFO_OUT_HEIGHT) return;
  const Ray ray = ifo_pixel_ray(px);
  float t0, t1, m = 0.0;
  if (ifo_box(ray, t0, t1))
    for (float t = t0 + 0.5 * P.step.x; t < t1; t += P.step.x) m = max(m, ifo_density(volume, ray.origin + t * ray.dir));
  imageStore(out_color, px, vec4(vec3(m), 1.0));
  imageStore(out_max, px, vec4(m, 0.0, 0.0, 0.0));
}
