#version 450
#extension GL_GOOGLE_include_directive : require
#include "ifo_frame.glsl"
layout(local_size_x = 8, local_size_y = 8) in;
layout(set = 0, binding = 0) uniform sampler3D volume;
layout(set = 0, binding = 1, rgba32f) uniform writeonly image2D out_color;
layout(set = 0, binding = 15, std140) uniform Params {
  vec4 cfg;  // x: step (length units), y: gain per length unit, z: difference distance (one voxel)
} P;

vec3 hue(float a) {  // a in [0, 1): a colour wheel
  return clamp(abs(mod(a * 6.0 + vec3(0.0, 4.0, 2.0), 6.0) - 3.0) - 1.0, 0.0, 1.0);
}

void main() {
  const ivec2 px = ivec2(gl_GlobalInvocationID.xy);
  if (px.x >= IFO_OUT_WIDTH || px.y >= IFO_OUT_HEIGHT) return;
  const Ray ray = ifo_pixel_ray(px);
  // The image plane's axes: the pixel footprint's directions, normalised.
  const vec3 right = normalize(IFO_FRAME.o_dx.xyz + IFO_FRAME.d_dx.xyz), down = normalize(IFO_FRAME.o_dy.xyz + IFO_FRAME.d_dy.xyz);
  const float h = P.cfg.z;
  vec2 g = vec2(0.0);
  float t0, t1;
  if (ifo_box(ray, t0, t1))
    for (float t = t0 + 0.5 * P.cfg.x; t < t1; t += P.cfg.x) {
      const vec3 p = ray.origin + t * ray.dir;
      g.x += (ifo_density(volume, p + h * right) - ifo_density(volume, p - h * right)) / (2.0 * h) * P.cfg.x;
      g.y += (ifo_density(volume, p + h * down) - ifo_density(volume, p - h * down)) / (2.0 * h) * P.cfg.x;
    }
  const float m = clamp(length(g) * P.cfg.y, 0.0, 1.0);
  const float a = (atan(g.y, g.x) + 3.14159265) / 6.2831853;
  imageStore(out_color, px, vec4(hue(a) * m, 1.0));
}
