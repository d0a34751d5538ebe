#include <interfero/app/session.hpp>

#include "session_internal.hpp"

#include <interfero/render/plan_host.hpp>

#include <spdlog/spdlog.h>

#include <chrono>
#include <cmath>
#include <memory>

namespace interfero::app {

void apply_camera(Session& s, double az_offset) {
  const auto& c = s.scene.camera;
  const auto extent = s.volume->extent();
  glm::dvec3 centre(extent[0] / 2, extent[1] / 2, extent[2] / 2);
  scene::Camera cam;
  if (!c.view.empty()) {
    cam = scene::axis_view(extent, c.view).take();  // (a view is checked where it is set: the overrides, the script)
  } else if (s.framed) {
    // The occupied extent as framed when the session started; zoom and pan about its centre.
    centre = s.framed->centre;
    const double diag = std::sqrt(extent[0] * extent[0] + extent[1] * extent[1] + extent[2] * extent[2]);
    cam = scene::orbit_camera(*s.framed, c.azimuth_deg + az_offset, c.elevation_deg, c.fov_deg,
                              double(s.frame.width) / double(s.frame.height),
                              c.orthographic ? scene::Projection::Orthographic : scene::Projection::Perspective, diag + 1.0);
  } else {
    cam = scene::orbit_camera(extent, c.azimuth_deg + az_offset, c.elevation_deg, c.fov_deg);
    if (c.orthographic) {
      const double diag = std::sqrt(extent[0] * extent[0] + extent[1] * extent[1] + extent[2] * extent[2]);
      cam.projection = scene::Projection::Orthographic;
      cam.ortho_height = diag;
      cam.ortho_width = diag * double(s.frame.width) / double(s.frame.height);
    }
  }
  s.frame.camera = c.zoom == 1 && c.pan == std::array<double, 2>{0, 0}
                       ? cam
                       : scene::zoom_and_pan(cam, centre, c.zoom, c.pan[0], c.pan[1]);
}

void Session::set_azimuth_offset(double degrees) { apply_camera(*this, degrees); }

// Under --storage auto, float data's format for the scene as it is: the rounding's criterion, and
// whether R32F texels would stay resident under `budget`.
Result<StorageChoice> auto_float_storage(const Session& s, render::BrickBudget budget) {
  budget.quantise_float_to_r16 = false;
  IFO_TRY(as_float, render::plan_device_volume(s.ctx->limits(), *s.volume, budget));
  return choose_storage(s.scene, *s.volume, s.index_map, s.frame.integrator, !as_float.streamed);
}

Status Session::ensure_storage() {
  if (storage != "auto" || volume->type != scene::VoxelType::F32 || !renderer) return Ok{};
  IFO_TRY(choice, auto_float_storage(*this, budget));
  if (choice.r16 == budget.quantise_float_to_r16) return Ok{};
  budget.quantise_float_to_r16 = choice.r16;
  const auto t0 = std::chrono::steady_clock::now();
  renderer->set_brick_budget(budget);
  IFO_TRY_STATUS(renderer->set_volume(volume, stats));
  spdlog::info("storage: float32 data now as {} ({}); uploading it again took {:.0f} ms", choice.r16 ? "R16" : "R32F",
               choice.why, std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
  return Ok{};
}

Session& Session::operator=(Session&& other) noexcept {
  if (this == &other) return *this;
  // (Session is final and has no const or reference members: ending and restarting its lifetime in
  // place is well defined.)
  std::destroy_at(this);
  std::construct_at(this, std::move(other));
  return *this;
}

Result<Session> open_session(const GlobalOptions& g, const RenderOptions& r) { return open_session(g, r, nullptr); }

Result<Session> open_session(const GlobalOptions& g, const RenderOptions& r, std::unique_ptr<gpu::Context> given_ctx) {
  IFO_TRY(s, load_session(r));
  IFO_TRY_STATUS(start_session(s, g, r, std::move(given_ctx)));
  return s;
}

}  // namespace interfero::app
