// What a mode's own pass knows about the frame (binding 14), and the ray helpers for a mode that
// brings its own ray loop (MIP, gradient illustration, ...). Include after `#version 450` and
// `#extension GL_GOOGLE_include_directive : require`. Lengths are in the volume's length unit.
#ifndef IFO_FRAME_GLSL
#define IFO_FRAME_GLSL
#include "ray_common.glsl"

layout(set = 0, binding = 14, std140) uniform IfoFrame {
  vec4 o, o_dx, o_dy;  // per-pixel ray: origin o + (i + 1/2) o_dx + (j + 1/2) o_dy ...
  vec4 d, d_dx, d_dy;  // ... direction normalize(d + (i + 1/2) d_dx + (j + 1/2) d_dy)
  vec4 extent;         // xyz: box size; w: the scene's step (length units)
  vec4 inv_extent;     // xyz: 1 / box size; w: 1 / (one voxel of the smallest spacing)
  vec4 norm;           // x: scale, y: offset: normalised value t = texel * scale + offset
  vec4 background;     // rgb, linear
  ivec4 size;          // xy: image size in pixels
} IFO_FRAME;

Ray ifo_pixel_ray(ivec2 px) {
  return pixel_ray(vec2(px) + 0.5, IFO_FRAME.o.xyz, IFO_FRAME.o_dx.xyz, IFO_FRAME.o_dy.xyz, IFO_FRAME.d.xyz,
                   IFO_FRAME.d_dx.xyz, IFO_FRAME.d_dy.xyz);
}

// The ray's interval inside the volume's box (t0 >= 0); false when it misses.
bool ifo_box(Ray r, out float t0, out float t1) { return intersect_box(r, IFO_FRAME.extent.xyz, t0, t1); }

// The normalised data value t in [0, 1] at a world position p (trilinear, texel centres at i + 1/2).
float ifo_density(sampler3D volume, vec3 p) {
  return clamp(textureLod(volume, p * IFO_FRAME.inv_extent.xyz, 0.0).r * IFO_FRAME.norm.x + IFO_FRAME.norm.y, 0.0, 1.0);
}
#endif
