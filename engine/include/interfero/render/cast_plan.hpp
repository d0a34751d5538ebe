#pragma once
// The renderer's planning steps between the modes' plans and the frame graph, pure (no device)
// and unit-tested on the CPU (tests/test_cast_plan.cpp):
//   merge_casts        the modes' cast requests into one fused ray cast per region and shear, each
//                      channel once; channels the full image's cast already computes are taken
//                      from there (a lens's DVR colour is its context's)
//   assign_empty_maps  a bit of the occupancy grid per distinct empty map, and each cast's mask
//   brick_sweep        the dispatches of a cast over a bricked volume, in ray order
#include <array>
#include <cstdint>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include <interfero/render/channel_program.hpp>
#include <interfero/scene/brick_layout.hpp>

namespace interfero::render {

// One mode's request: channels cast together over one region (with the twin's shear if any).
struct CastRequest {
  std::string key;            // "ray.full" or "ray.x0_y0_x1_y1", "+shear…" with a twin channel
  std::array<int, 4> rect{};  // pixels [x0, x1) x [y0, y1)
  IfoRegion region{IFO_REGION_FULL, 0, 0, 1, 1, 0};
  float shear_right = 0, shear_down = 0;
  std::vector<ChannelSpec> channels;
  std::vector<std::string> names;  // each channel's graph resource
};

struct CastPlan {
  std::map<std::string, CastRequest> casts;   // by key: every channel once
  std::map<std::string, std::string> alias;   // a dropped channel's name -> the name computing it
};
CastPlan merge_casts(const std::vector<CastRequest>& requests);

// Two empty maps are the same map when their points are the same bytes.
bool same_map(const std::vector<IfoMapPoint>& a, const std::vector<IfoMapPoint>& b);

struct EmptyMaps {
  std::vector<std::vector<IfoMapPoint>> maps;  // bit k's map, at most 8
  std::map<std::string, int> mask;             // by cast key; -1: the cast cannot skip
};
EmptyMaps assign_empty_maps(const std::map<std::string, CastRequest>& casts);

// One dispatch of a bricked cast (ray_loop.glsl, BRICK_AXIS).
struct BrickDispatch {
  size_t brick = 0;
  int sweep = 0;  // +1, -1, or 0 when a single sweep takes every pixel
  bool last = false;
  float owned_lo = 0, owned_hi = 0, tex_lo = 0, tex_inv_len = 0;
  std::array<int, 4> rect{};
};
// `dirs`: the camera's direction basis (d, d_dx, d_dy: a pixel's ray is normalize(d + (i+½) d_dx +
// (j+½) d_dy)); `project(lo, hi)`: the pixel rectangle a box projects into; `rect` the cast's
// dispatch rectangle, `region` its whole region (the sweep's last dispatch covers it).
std::vector<BrickDispatch> brick_sweep(const scene::BrickLayout& layout, double spacing, int64_t slot_length,
                                       const std::array<glm::dvec3, 3>& dirs, const std::array<int, 4>& rect,
                                       const std::array<int, 4>& region, const glm::dvec3& box_hi,
                                       const std::function<std::array<int, 4>(const glm::dvec3&, const glm::dvec3&)>& project);

std::array<int, 4> intersect_rects(const std::array<int, 4>& a, const std::array<int, 4>& b);

}  // namespace interfero::render
