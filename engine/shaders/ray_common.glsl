// Shared ray setup for every ray loop: the camera's per-pixel ray (the same affine basis the CPU
// reference uses, see scene/camera.hpp) and the exact entry and exit through the volume box.
#ifndef IFO_RAY_COMMON_GLSL
#define IFO_RAY_COMMON_GLSL

struct Ray {
  vec3 origin;
  vec3 dir;  // unit length, so ray parameters are length units
};

Ray pixel_ray(vec2 pixel_centre, vec3 o, vec3 o_dx, vec3 o_dy, vec3 d, vec3 d_dx, vec3 d_dy) {
  Ray r;
  r.origin = o + pixel_centre.x * o_dx + pixel_centre.y * o_dy;
  r.dir = normalize(d + pixel_centre.x * d_dx + pixel_centre.y * d_dy);
  return r;
}

// Slab test against the box [0, extent]. Axes the ray runs parallel to are tested by position, not
// by dividing by zero, so rays along a face are neither lost nor NaN.
bool intersect_box(Ray r, vec3 extent, out float t0, out float t1) {
  t0 = -3.0e38;
  t1 = 3.0e38;
  for (int a = 0; a < 3; ++a) {
    if (abs(r.dir[a]) < 1e-12) {
      if (r.origin[a] < 0.0 || r.origin[a] > extent[a]) return false;
    } else {
      float inv = 1.0 / r.dir[a];
      float ta = (0.0 - r.origin[a]) * inv;
      float tb = (extent[a] - r.origin[a]) * inv;
      t0 = max(t0, min(ta, tb));
      t1 = min(t1, max(ta, tb));
    }
  }
  t0 = max(t0, 0.0);  // a camera inside the volume starts at the eye
  return t1 > t0;
}

#ifdef RAY_SETUP_DOUBLE
// The same in double precision, for the per-ray setup only (the sample loop stays in float): a
// float eye several hundred length units from the box rounds every ray's entry by ~3e-5 length
// units, which floors the OPD's relative error near 1e-5; in double the floor is the float loop's.
struct RayD {
  dvec3 origin;
  dvec3 dir;
};

RayD pixel_ray(dvec2 c, dvec3 o, dvec3 o_dx, dvec3 o_dy, dvec3 d, dvec3 d_dx, dvec3 d_dy) {
  RayD r;
  r.origin = o + c.x * o_dx + c.y * o_dy;
  r.dir = normalize(d + c.x * d_dx + c.y * d_dy);
  return r;
}

bool intersect_box(RayD r, dvec3 extent, out double t0, out double t1) {
  t0 = -3.0e38;
  t1 = 3.0e38;
  for (int a = 0; a < 3; ++a) {
    if (abs(r.dir[a]) < 1e-12) {
      if (r.origin[a] < 0.0 || r.origin[a] > extent[a]) return false;
    } else {
      double inv = 1.0 / r.dir[a];
      double ta = (0.0 - r.origin[a]) * inv;
      double tb = (extent[a] - r.origin[a]) * inv;
      t0 = max(t0, min(ta, tb));
      t1 = min(t1, max(ta, tb));
    }
  }
  t0 = max(t0, 0.0);
  return t1 > t0;
}
#endif

#endif
