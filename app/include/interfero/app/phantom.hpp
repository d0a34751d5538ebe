#pragma once
// Bundled synthetic specimens, generated in code and deterministic (same bytes on every machine).

#include <array>
#include <string>
#include <vector>

#include <interfero/scene/volume.hpp>

namespace interfero::app {

// "cell": a cell-like specimen (plasma membrane, cytoplasm, a denser nucleus with its envelope and a
//         nucleolus, thin filaments, vesicles, noise), uint16, size^3 voxels. The default specimen.
// "blobs": four Gaussian blobs, a spherical shell and uniform noise (the VTK peer's phantom shape), float32.
// "smooth": four broad Gaussian blobs, float32, no noise: smooth everywhere (convergence studies).
// "ramp":  D = x/(nx) along x, float32: linear along every ray, handy for exact-quadrature checks.
// "microvilli": a tomogram of a cell surface (membrane sheet, microvilli with actin cores), float32,
//         any dimensions (the method's tomogram is 1747x1742x221).
Result<scene::Volume> make_phantom(const std::string& name, int64_t size);
Result<scene::Volume> make_phantom(const std::string& name, const std::array<int64_t, 3>& dims);
std::vector<std::string> phantom_names();

}  // namespace interfero::app
