#pragma once
// The exact optical path difference of the trilinear field, in double precision.
//
// Along a ray, the device's trilinear interpolant (texel centres at i + 1/2, clamped to the edge
// texels) is one polynomial of degree <= 3 in the ray parameter between consecutive crossings of
// the voxel-centre planes x = (k + 1/2) * spacing (and the box faces). Where the index map f is
// linear over the values a piece takes (checked against the cell's corner values, which bound the
// trilinear interpolant), f(D(t)) is a cubic and Simpson's rule on the piece is exact. Where a kink
// of f (a point of the index map) may lie inside, the piece is integrated by adaptive Simpson to
// 1e-12 of the piece's integral (each half given half the tolerance). Sums are in double. Rays
// are the same rays the device casts.

#include <array>
#include <vector>

#include <interfero/scene/texels.hpp>
#include <interfero/scene/camera.hpp>
#include <interfero/scene/index_map.hpp>
#include <interfero/scene/slicer.hpp>

#include <optional>
#include <interfero/scene/volume.hpp>

#include <glm/glm.hpp>

namespace interfero::optics {

class ExactOpd {
 public:
  ExactOpd(const scene::Volume& v, const scene::VolumeStats& stats, const scene::IndexMap& f);
  // Integral of f(D) ds along origin + s * dir (dir unit length) over the ray's part inside the box.
  double ray(const glm::dvec3& origin, const glm::dvec3& dir) const;
  // Per pixel, rows going down; with a shear (length units along the camera's right and down),
  // the sheared-pair difference OPD(x) - OPD(x + s) instead.
  std::vector<double> image(const scene::Camera& cam, int width, int height) const;
  std::vector<double> sheared_difference(const scene::Camera& cam, int width, int height, double shear_right,
                                         double shear_down) const;
  // Integrate only the slicer's slab from now on.
  void set_slab(const std::optional<scene::Slab>& slab) { slab_ = slab; }
  // f at a world position (the integrand).
  double integrand(const glm::dvec3& p) const;

 private:
  double piece(const glm::dvec3& o, const glm::dvec3& d, double a, double b) const;
  const scene::Volume& v_;
  scene::VolumeNormalisation norm_;
  const scene::IndexMap& f_;
  std::vector<double> kinks_;
  std::optional<scene::Slab> slab_;
};

}  // namespace interfero::optics
