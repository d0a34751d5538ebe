#pragma once
// Double-precision CPU reference of the DVR ray loop's discrete model (see ray_loop.glsl and modes/optics/shaders/dvr_color.glsl): the same
// rays, the same segments and midpoint samples, trilinear interpolation of the stored texels with
// Vulkan's texel-centre convention and clamp-to-edge, the same piecewise-linear transfer function,
// the same opacity correction and termination. What differs is only float vs double arithmetic.

#include <array>
#include <vector>

#include <interfero/scene/texels.hpp>
#include <interfero/scene/camera.hpp>
#include <interfero/scene/slicer.hpp>

#include <optional>
#include <interfero/scene/transfer_function.hpp>
#include <interfero/scene/volume.hpp>

namespace interfero::optics {

struct ReferenceSettings {
  int width = 0, height = 0;
  scene::Camera camera;
  double step_voxels = 1.0;
  std::array<double, 3> background{0, 0, 0};
  double termination_alpha = 0.999;
  std::optional<scene::Slab> slab;
};

// Trilinear interpolation of the device's stored texels at position p in index units
// (voxel i's centre at i + 1/2), clamped to the edge texels.
double sample_trilinear(const scene::Volume& v, double x, double y, double z);

// Exact ray/box interval [t0, t1] (t0 >= 0); false when the ray misses.
bool intersect_box(const glm::dvec3& o, const glm::dvec3& d, const std::array<double, 3>& extent, double& t0, double& t1);

// RGBA per pixel, rows going down: premultiplied colour over the background, and accumulated alpha.
std::vector<double> reference_dvr(const scene::Volume& v, const scene::VolumeStats& stats,
                                  const scene::TransferFunction& tf, const ReferenceSettings& s);

}  // namespace interfero::optics
