// The first half of the fused ray loop: what every channel's hooks may use (docs/writing-a-mode.md,
// "The GLSL side"). The host compiles, in this order:
//   #version 450, its defines (IFO_ABI_VERSION, IFO_CHANNELS, SLAB, BRICK_AXIS, ...)
//   ray_head.glsl        this file: the frame's block, the volume, ifo_sample(), the channels' parameters
//   each channel's hooks, inside  #define IFO_CH(name) ch<i>_##name  and  #define IFO_PARAM(k) ...
//   the generated glue   per-channel state, combine, outputs, ifo_primary() / ifo_pair() / ifo_twin()
//   ray_loop.glsl        rays, box, slab, bricks, empty-space trim, the segment loop, main()
//
// Defines a channel may rely on (ABI version 2):
//   IFO_ABI_VERSION   2
//   IFO_STEP_IS_REF   defined when the step equals the opacity reference length (one voxel of the
//                     smallest spacing): a full segment then needs no opacity correction
// Functions and values:
//   float ifo_sample(vec3 p)       normalised value in [0, 1] at world position p (trilinear, texel
//                                  centres at i + 1/2; bricks: reads within the channel's declared
//                                  neighbourhood of the sample point are exact)
//   float ifo_inv_ref_length()     1 / (one voxel of the scene's voxel-relative parameters: the smallest
//                                  spacing, the full resolution's for a pyramid level), per length unit
//   float ifo_step()               the ray loop's step, length units
//   vec3 ifo_ray_dir()             the current ray's unit direction (world)
//   IFO_PARAM(k)                   the channel's k-th parameter vec4
#extension GL_GOOGLE_include_directive : require
#include "ray_common.glsl"

#ifdef RAY_SETUP_DOUBLE
#define real double
#define real3 dvec3
#define real4 dvec4
#define RayR RayD
#else
#define real float
#define real3 vec3
#define real4 vec4
#define RayR Ray
#endif

layout(local_size_x = 8, local_size_y = 8) in;

layout(set = 0, binding = 0) uniform sampler3D u_volume;
layout(set = 0, binding = 2, std140) uniform RayParams {
  // The camera's ray basis and the shear in double, first so that std140 puts them at offset 0
  // (read only with RAY_SETUP_DOUBLE, when the device has shaderFloat64).
  dvec4 o64, o_dx64, o_dy64, d64, d_dx64, d_dy64, shear64;
  dvec4 slab64;     // xyz: slab normal; w: dot(slab centre, normal) (SLAB)
  vec4 o, o_dx, o_dy;
  vec4 d, d_dx, d_dy;
  vec4 extent;      // xyz: box size (length units); w: step (length units)
  vec4 inv_extent;  // xyz: 1 / box size; w: 1 / reference length for opacity (one voxel of the smallest spacing)
  vec4 norm;        // x: scale, y: offset (normalised value = texel * scale + offset); z: termination alpha
  ivec4 region;     // pixel rectangle [x0, x1) x [y0, y1)
  vec4 shear;       // xyz: offset of the twin ray, length units (the image-plane shear in world space)
  vec4 slab;        // xyz: slab normal; w: dot(slab centre, normal) (SLAB)
  vec4 slab_half;   // x: half the slab's thickness, length units
  vec4 circle;      // a circular lens: xy centre, z radius (pixels, with a margin); w > 0.5 when in use
  // BRICK_AXIS: x, y: owned range along the axis [lo, hi) (length units, +-huge at the volume's
  // faces); z: where the brick's image starts along the axis, w: 1 / its length (length units).
  vec4 brick;
  // x: the sweep this dispatch belongs to (+1 increasing, -1 decreasing, 0 every pixel);
  // y > 0.5: last dispatch of the sweep (store the final values); z > 0.5: fill only (no ray: every
  // pixel of the region gets what a ray that misses the box leaves); w > 0.5: store only (a split
  // render's reduced states, render/split_cast.cpp: each pixel's state is read and stored, no ray).
  vec4 brick_sweep;
  // SKIP_EMPTY: cells.xyz: cells per length unit along each axis; cell_dims.xyz: the grid's cells,
  // cell_dims.w: the byte where this cast's distance field starts in the occupancy buffer.
  vec4 cells;
  ivec4 cell_dims;
} P;

// Every channel's parameters, one array (each channel's IFO_PARAM(k) is offset to its own part).
layout(set = 0, binding = 7, std140) uniform ChannelParams { vec4 ifo_channel_params[IFO_PARAM_VEC4S]; };

vec3 g_ray_dir;

// The bound image's normalised coordinates of world position p (a brick's own along BRICK_AXIS).
vec3 ifo_texcoord(vec3 p) {
  vec3 c = p * P.inv_extent.xyz;
#ifdef BRICK_AXIS
  c[BRICK_AXIS] = (p[BRICK_AXIS] - P.brick.z) * P.brick.w;
#endif
  return c;
}

float ifo_sample(vec3 p) { return clamp(textureLod(u_volume, ifo_texcoord(p), 0.0).r * P.norm.x + P.norm.y, 0.0, 1.0); }

vec3 g_shear;  // the twin's offset in float (the core's per-sample difference)

#ifdef IFO_PL_EXACT
#include "pl_exact.glsl"
#define IFO_SEG(a, b) g_seg_a = (a); g_seg_b = (b)
#else
#define IFO_SEG(a, b)
#endif

float ifo_inv_ref_length() { return P.inv_extent.w; }
float ifo_step() { return P.extent.w; }
vec3 ifo_ray_dir() { return g_ray_dir; }
