// Shared ray setup for every ray loop: the camera's per-pixel ray (the same affine basis the CPU
// reference uses, see scene/camera.hpp) and the exact entry and exit through the volume box.
#ifndef IFO_RAY_COMMON_GLSL
#define IFO_RAY_COMMON_GLSL

// The camera's per-pixel ray and its box intersection, written once for both precisions:
// IFO_RAY_SETUP(RAY, REAL, REAL2, REAL3) declares the struct RAY and its pixel_ray and
// intersect_box in REAL. Float always (the modes' own loops, ifo_frame.glsl); double with
// RAY_SETUP_DOUBLE, for the per-ray setup only (the sample loop stays in float): a float eye several
// hundred length units from the box rounds every ray's entry by ~3e-5 length units, which floors the
// OPD's relative error near 1e-5; in double the floor is the float loop's.
//   pixel_ray: origin and unit direction (ray parameters are then length units) at a pixel centre.
//   intersect_box: the slab test against the box [0, extent]; axes the ray runs parallel to are
//   tested by position, not by dividing by zero, so rays along a face are neither lost nor NaN; a
//   camera inside the volume starts at the eye.
#define IFO_RAY_SETUP(RAY, REAL, REAL2, REAL3)                                                          \
  struct RAY {                                                                                          \
    REAL3 origin;                                                                                       \
    REAL3 dir;                                                                                          \
  };                                                                                                    \
  RAY pixel_ray(REAL2 c, REAL3 o, REAL3 o_dx, REAL3 o_dy, REAL3 d, REAL3 d_dx, REAL3 d_dy) {            \
    RAY r;                                                                                              \
    r.origin = o + c.x * o_dx + c.y * o_dy;                                                             \
    r.dir = normalize(d + c.x * d_dx + c.y * d_dy);                                                     \
    return r;                                                                                           \
  }                                                                                                     \
  bool intersect_box(RAY r, REAL3 extent, out REAL t0, out REAL t1) {                                   \
    t0 = -3.0e38;                                                                                       \
    t1 = 3.0e38;                                                                                        \
    for (int a = 0; a < 3; ++a) {                                                                       \
      if (abs(r.dir[a]) < 1e-12) {                                                                      \
        if (r.origin[a] < 0.0 || r.origin[a] > extent[a]) return false;                                 \
      } else {                                                                                          \
        REAL inv = 1.0 / r.dir[a];                                                                      \
        REAL ta = (0.0 - r.origin[a]) * inv;                                                            \
        REAL tb = (extent[a] - r.origin[a]) * inv;                                                      \
        t0 = max(t0, min(ta, tb));                                                                      \
        t1 = min(t1, max(ta, tb));                                                                      \
      }                                                                                                 \
    }                                                                                                   \
    t0 = max(t0, 0.0);                                                                                  \
    return t1 > t0;                                                                                     \
  }

IFO_RAY_SETUP(Ray, float, vec2, vec3)
#ifdef RAY_SETUP_DOUBLE
IFO_RAY_SETUP(RayD, double, dvec2, dvec3)
#endif

#endif
