#pragma once
// Cameras in the volume's world (length units, box from 0 to extent). Image axes: x to the right,
// rows going down; the camera basis is right-handed with right x down = forward.

#include <array>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include <interfero/core/error.hpp>

namespace interfero::scene {

enum class Projection { Perspective, Orthographic };

// Per-pixel ray, shared by the GPU ray loop and the CPU reference so that both cast the very same
// rays: for pixel (i, j) with centre (i + 1/2, j + 1/2),
//   origin    = o + (i + 1/2) * o_dx + (j + 1/2) * o_dy
//   direction = normalize(d + (i + 1/2) * d_dx + (j + 1/2) * d_dy)
struct RayBasis {
  glm::dvec3 o{0}, o_dx{0}, o_dy{0};
  glm::dvec3 d{0}, d_dx{0}, d_dy{0};
};

struct Camera {
  Projection projection = Projection::Perspective;
  glm::dvec3 position{0};  // eye (perspective) or centre of the image plane (orthographic)
  glm::dvec3 forward{0, 0, 1}, right{1, 0, 0}, down{0, 1, 0};
  double fov_y_deg = 30.0;                    // perspective: full vertical view angle
  double ortho_width = 1, ortho_height = 1;  // orthographic: image extent in length units

  RayBasis ray_basis(int width, int height) const;
};

// Looking at `target` from `eye`, with `up` the image's up direction.
Camera look_at(glm::dvec3 eye, glm::dvec3 target, glm::dvec3 up, double fov_y_deg);

// The three-quarter orbit used by the benchmark and the peer: eye = c + dist*(cos el sin az,
// -cos el cos az, sin el), up +z, distance R/sin(fov/2) with R half the box diagonal (the box fills
// the view), looking at the box centre.
Camera orbit_camera(const std::array<double, 3>& extent, double azimuth_deg, double elevation_deg, double fov_y_deg);

// An orbit about `centre` at a fixed distance (perspective) or image height (orthographic), so that
// turning the camera (a turntable, a drag in the viewer) keeps the framing chosen once.
struct OrbitFit {
  glm::dvec3 centre{0};
  double distance = 1;      // perspective: eye to centre, length units
  double ortho_height = 1;  // orthographic: image height, length units
};

// The orbit that fits `points` (world; e.g. the occupied cells' corners) to a frame of `aspect` =
// width / height seen from orbit_camera's angles: about `centre`, as close as the points allow with
// `margin` (a fraction of the half frame, e.g. 0.05) free on every side of the nearest-fitting
// point. The perspective eye may end up inside the volume's box (rays then start at the eye).
OrbitFit fit_orbit(const std::vector<glm::dvec3>& points, const glm::dvec3& centre, double azimuth_deg,
                   double elevation_deg, double fov_y_deg, double aspect, double margin);
// The camera of `fit` at these angles (orthographic rays start a `reach` before the centre: more
// than the volume's diagonal, so nothing is cut).
Camera orbit_camera(const OrbitFit& fit, double azimuth_deg, double elevation_deg, double fov_y_deg, double aspect,
                    Projection projection, double reach);

// Magnifies `c` by `zoom` about the image centre and moves the point `centre` (world) by `pan`
// image heights across the image (x right, y down): the viewer's zoom and pan. Perspective keeps its
// eye distance and narrows the view angle; orthographic shrinks its extent. The image height at
// `centre`'s depth is the unit of the pan, so the point lands exactly (pan_x, pan_y) heights off the
// centre whatever the projection.
Camera zoom_and_pan(Camera c, const glm::dvec3& centre, double zoom, double pan_x, double pan_y);

// `--view +z` and friends: orthographic along an axis, covering exactly the box's cross-section.
// +z: right +x, down +y.  +x: right +y, down +z.  +y: right +z, down +x (cyclic). The negative views
// keep `down` and flip `right`, so the basis stays right-handed.
Result<Camera> axis_view(const std::array<double, 3>& extent, const std::string& view);
// The voxel counts across the image for an axis view (the default --size there).
std::array<int64_t, 2> axis_view_size(const std::array<int64_t, 3>& dims, const std::string& view);

}  // namespace interfero::scene
