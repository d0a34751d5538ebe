#include <interfero/scene/slicer.hpp>

#include <cmath>
#include <numbers>

namespace interfero::scene {

bool Slab::clip(const glm::dvec3& o, const glm::dvec3& d, double& t0, double& t1) const {
  const double dn = glm::dot(d, normal), on = glm::dot(o, normal);
  if (std::abs(dn) < 1e-12) {
    if (std::abs(on - plane) > half) return false;
  } else {
    const double ta = (plane - half - on) / dn, tb = (plane + half - on) / dn;
    t0 = std::max(t0, std::min(ta, tb));
    t1 = std::min(t1, std::max(ta, tb));
  }
  return t1 > t0;
}

glm::dvec3 slicer_normal(const SlicerSpec& s) {
  glm::dvec3 n;
  if (s.normal) {
    n = glm::normalize(*s.normal);
  } else {
    const double k = std::numbers::pi / 180.0;
    const double ax = s.rotation_deg[0] * k, ay = s.rotation_deg[1] * k, az = s.rotation_deg[2] * k;
    // R = Rz * Ry * Rx applied to the box's local z axis.
    glm::dvec3 v(0, 0, 1);
    v = glm::dvec3(v.x, std::cos(ax) * v.y - std::sin(ax) * v.z, std::sin(ax) * v.y + std::cos(ax) * v.z);
    v = glm::dvec3(std::cos(ay) * v.x + std::sin(ay) * v.z, v.y, -std::sin(ay) * v.x + std::cos(ay) * v.z);
    v = glm::dvec3(std::cos(az) * v.x - std::sin(az) * v.y, std::sin(az) * v.x + std::cos(az) * v.y, v.z);
    n = glm::normalize(v);
  }
  // Snap to the nearest axis when within snap_deg (the box then sits square on the slide).
  int best = 0;
  for (int a = 1; a < 3; ++a)
    if (std::abs(n[a]) > std::abs(n[best])) best = a;
  if (std::acos(std::min(1.0, std::abs(n[best]))) <= s.snap_deg * std::numbers::pi / 180.0) {
    glm::dvec3 axis(0);
    axis[best] = n[best] > 0 ? 1.0 : -1.0;
    n = axis;
  }
  return n;
}

Result<Slab> make_slab(const SlicerSpec& s, const std::array<double, 3>& e) {
  if (!(s.thickness > 0) || !std::isfinite(s.thickness))
    return input_error(fmt::format("slicer: thickness {} must be a positive length", s.thickness));
  if (!std::isfinite(s.center)) return input_error("slicer: the centre must be finite");
  if (s.normal && !(glm::length(*s.normal) > 0)) return input_error("slicer: the normal must not be zero");
  Slab slab;
  slab.normal = slicer_normal(s);
  const glm::dvec3 c(e[0] / 2, e[1] / 2, e[2] / 2);
  slab.plane = glm::dot(c, slab.normal) + s.center;
  slab.half = 0.5 * s.thickness;
  return slab;
}

}  // namespace interfero::scene
