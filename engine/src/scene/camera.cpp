#include <interfero/scene/camera.hpp>

#include <algorithm>
#include <cmath>
#include <numbers>

namespace interfero::scene {

RayBasis Camera::ray_basis(int width, int height) const {
  RayBasis b;
  if (projection == Projection::Perspective) {
    const double ty = std::tan(0.5 * fov_y_deg * std::numbers::pi / 180.0);
    const double tx = ty * double(width) / double(height);
    b.o = position;
    b.d = forward - tx * right - ty * down;
    b.d_dx = (2.0 * tx / width) * right;
    b.d_dy = (2.0 * ty / height) * down;
  } else {
    b.o = position - 0.5 * ortho_width * right - 0.5 * ortho_height * down;
    b.o_dx = (ortho_width / width) * right;
    b.o_dy = (ortho_height / height) * down;
    b.d = forward;
  }
  return b;
}

Camera look_at(glm::dvec3 eye, glm::dvec3 target, glm::dvec3 up, double fov_y_deg) {
  Camera c;
  c.projection = Projection::Perspective;
  c.position = eye;
  c.forward = glm::normalize(target - eye);
  glm::dvec3 r = glm::cross(c.forward, up);
  if (glm::length(r) < 1e-12) r = glm::cross(c.forward, glm::dvec3(0, 1, 0));  // looking along up
  c.right = glm::normalize(r);
  c.down = glm::cross(c.forward, c.right);
  c.fov_y_deg = fov_y_deg;
  return c;
}

namespace {
glm::dvec3 away_from(double azimuth_deg, double elevation_deg) {
  const double deg = std::numbers::pi / 180.0;
  const double az = azimuth_deg * deg, el = elevation_deg * deg;
  return {std::cos(el) * std::sin(az), -std::cos(el) * std::cos(az), std::sin(el)};
}
}  // namespace

Camera orbit_camera(const std::array<double, 3>& extent, double azimuth_deg, double elevation_deg, double fov_y_deg) {
  const glm::dvec3 c(extent[0] / 2, extent[1] / 2, extent[2] / 2);
  const double R = 0.5 * std::sqrt(extent[0] * extent[0] + extent[1] * extent[1] + extent[2] * extent[2]);
  const double deg = std::numbers::pi / 180.0;
  const double dist = R / std::sin(0.5 * fov_y_deg * deg);
  const glm::dvec3 eye = c + dist * away_from(azimuth_deg, elevation_deg);
  return look_at(eye, c, glm::dvec3(0, 0, 1), fov_y_deg);
}

OrbitFit fit_orbit(const std::vector<glm::dvec3>& points, const glm::dvec3& centre, double azimuth_deg,
                   double elevation_deg, double fov_y_deg, double aspect, double margin) {
  const Camera cam = look_at(centre + away_from(azimuth_deg, elevation_deg), centre, glm::dvec3(0, 0, 1), fov_y_deg);
  const double keep = 1.0 - std::clamp(margin, 0.0, 0.9);
  const double ty = std::tan(0.5 * fov_y_deg * std::numbers::pi / 180.0) * keep, tx = ty * aspect;
  OrbitFit f;
  f.centre = centre;
  double dist = 0, half_w = 0, half_h = 0;
  for (const auto& p : points) {
    const glm::dvec3 q = p - centre;
    const double x = glm::dot(q, cam.right), y = glm::dot(q, cam.down), z = glm::dot(q, cam.forward);
    // The point at depth dist + z lies inside the frame when |x| <= tx (dist + z) and |y| <= ty (dist + z).
    dist = std::max({dist, std::abs(x) / tx - z, std::abs(y) / ty - z});
    half_w = std::max(half_w, std::abs(x));
    half_h = std::max(half_h, std::abs(y));
  }
  f.distance = std::max(dist, 1e-9);
  f.ortho_height = std::max({2.0 * half_h, 2.0 * half_w / aspect, 1e-12}) / keep;
  return f;
}

Camera orbit_camera(const OrbitFit& fit, double azimuth_deg, double elevation_deg, double fov_y_deg, double aspect,
                    Projection projection, double reach) {
  const glm::dvec3 away = away_from(azimuth_deg, elevation_deg);
  Camera cam = look_at(fit.centre + fit.distance * away, fit.centre, glm::dvec3(0, 0, 1), fov_y_deg);
  if (projection == Projection::Orthographic) {
    cam.projection = Projection::Orthographic;
    cam.position = fit.centre + reach * away;
    cam.ortho_height = fit.ortho_height;
    cam.ortho_width = fit.ortho_height * aspect;
  }
  return cam;
}

Camera zoom_and_pan(Camera c, const glm::dvec3& centre, double zoom, double pan_x, double pan_y) {
  double height = 0;  // the image's height at the centre's depth, length units
  if (c.projection == Projection::Perspective) {
    const double deg = std::numbers::pi / 180.0;
    const double half = std::tan(0.5 * c.fov_y_deg * deg) / zoom;
    c.fov_y_deg = 2.0 * std::atan(half) / deg;
    height = 2.0 * glm::dot(centre - c.position, c.forward) * half;
  } else {
    c.ortho_width /= zoom;
    c.ortho_height /= zoom;
    height = c.ortho_height;
  }
  // The camera moves against the pan so that the scene follows it.
  c.position -= height * (pan_x * c.right + pan_y * c.down);
  return c;
}

namespace {
struct AxisSpec {
  int fwd, right, down;
  double sign;
};
bool parse_axis(const std::string& view, AxisSpec& s) {
  if (view.size() != 2 || (view[0] != '+' && view[0] != '-')) return false;
  const int a = view[1] == 'x' ? 0 : view[1] == 'y' ? 1 : view[1] == 'z' ? 2 : -1;
  if (a < 0) return false;
  s.fwd = a;
  s.right = (a + 1) % 3;
  s.down = (a + 2) % 3;
  s.sign = view[0] == '+' ? 1.0 : -1.0;
  return true;
}
}  // namespace

Result<Camera> axis_view(const std::array<double, 3>& extent, const std::string& view) {
  AxisSpec s;
  if (!parse_axis(view, s)) return input_error(fmt::format("--view '{}': expected one of +x -x +y -y +z -z", view));
  Camera c;
  c.projection = Projection::Orthographic;
  c.forward = glm::dvec3(0);
  c.right = glm::dvec3(0);
  c.down = glm::dvec3(0);
  c.forward[s.fwd] = s.sign;
  c.right[s.right] = s.sign;
  c.down[s.down] = 1.0;
  glm::dvec3 centre(extent[0] / 2, extent[1] / 2, extent[2] / 2);
  // Start the rays one box length before the box; entry/exit are exact, so this only needs to be outside.
  c.position = centre - c.forward * (extent[s.fwd] + 1.0);
  c.ortho_width = extent[s.right];
  c.ortho_height = extent[s.down];
  return c;
}

std::array<int64_t, 2> axis_view_size(const std::array<int64_t, 3>& dims, const std::string& view) {
  AxisSpec s;
  if (!parse_axis(view, s)) return {0, 0};
  return {dims[s.right], dims[s.down]};
}

}  // namespace interfero::scene
