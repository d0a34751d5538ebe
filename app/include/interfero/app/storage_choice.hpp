#pragma once
// Which device format float data gets when the command line leaves it to the scene (--storage auto,
// the default): R16_UNORM over the data range where the quantisation error it adds is far below what
// the scene's modes need AND the float texels would not all stay resident on the device (R16 halves
// the bytes, so fewer bricks stream); R32F otherwise. Speed is not a reason on lavapipe: R16 filtering
// measured 17 % slower there (the VTK peer's scene, five interleaved pairs: DVR 68 against 58 ms, the
// bare sampling loop 109 against 86 ms). The accuracy criterion (docs/numerics.md, "Storage"):
// half a step, eps = 0.5 / 65535 = 7.6e-6 of the data range, propagated through each map's steepest
// piece, must stay
//   - below 1e-5 of the index map's largest f (1 % of the OPD's stated 1e-3 relative tolerance),
//   - below 1e-4 of the transfer function's largest opacity (far below an 8-bit display's 4e-3),
//   - below 1e-3 fringe for a given wavelength: eps_map * d_max / lambda, d_max <= f_max * the box's
//     diagonal (stiff specimens),
// and no mode may ask for a shear below one voxel (a sub-voxel dOPD is a difference of nearby samples,
// in which the rounding does not cancel) or the exact integrator (its claims are at 1e-7).
// Integer data is stored exactly either way (uint8 widened, uint16 as is): the choice is float's only.

#include <string>

#include <interfero/render/renderer.hpp>
#include <interfero/scene/index_map.hpp>
#include <interfero/app/scene_file.hpp>

namespace interfero::app {

struct StorageChoice {
  bool r16 = false;
  std::string why;  // one clause for the log: the figures, or the need that keeps float
};

// `float_resident`: the float texels would all stay resident (no brick streamed).
StorageChoice choose_storage(const app::Scene& sc, const scene::Volume& v, const scene::IndexMap& map,
                             render::Integrator integrator, bool float_resident);

}  // namespace interfero::app
