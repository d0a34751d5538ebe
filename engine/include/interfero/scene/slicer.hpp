#pragma once
// The specimen slicer: an oriented box (its rotation stored in the scene) whose local z axis is the
// normal of two parallel clipping planes, like a section on a slide. Only the slab between the planes
// is integrated, for DVR and OPD alike. Positions and thickness are in the volume's length unit; the
// slab's centre is measured along the normal from the volume's centre, so 0 is the middle.

#include <array>
#include <optional>

#include <glm/glm.hpp>

#include <interfero/core/error.hpp>

namespace interfero::scene {

struct SlicerSpec {
  std::array<double, 3> rotation_deg{0, 0, 0};  // the box's rotation, XYZ Euler angles (degrees)
  double center = 0;     // slab centre along the normal from the volume centre, length units
  double thickness = 0;  // length units, > 0
  double snap_deg = 3;   // the normal snaps to the nearest axis within this angle
  std::optional<glm::dvec3> normal;  // given directly (--slab-normal), instead of the rotation
};

// What the ray loop needs: the slab {p : |dot(p, normal) - plane| <= half}.
struct Slab {
  glm::dvec3 normal{0, 0, 1};
  double plane = 0;  // dot(centre of the slab, normal), length units
  double half = 0;   // half the thickness
  // Clips the ray interval [t0, t1] to the slab; false when nothing is left.
  bool clip(const glm::dvec3& o, const glm::dvec3& d, double& t0, double& t1) const;
};

// The normal from the rotation (or given), snapped to an axis when within snap_deg of it.
glm::dvec3 slicer_normal(const SlicerSpec& s);
Result<Slab> make_slab(const SlicerSpec& s, const std::array<double, 3>& volume_extent);

}  // namespace interfero::scene
