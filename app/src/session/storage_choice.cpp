#include <interfero/app/storage_choice.hpp>

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <vector>

namespace interfero::app {

namespace {

constexpr double kEps = 0.5 / 65535.0;  // half an R16 step, in the normalised value t

// The steepest piece's slope (per unit t) relative to the largest |value|: the relative error a
// change of t by kEps can make, over kEps.
template <class Points, class Value>
double relative_slope(const Points& pts, Value value) {
  double top = 0, slope = 0;
  for (const auto& p : pts) top = std::max(top, std::abs(value(p)));
  for (size_t i = 1; i < pts.size(); ++i) {
    const double dt = pts[i].t - pts[i - 1].t;
    const double dv = std::abs(value(pts[i]) - value(pts[i - 1]));
    if (dv == 0) continue;
    if (!(dt > 0)) return 1e300;  // a jump: any rounding across it is the whole step
    slope = std::max(slope, dv / dt);
  }
  return top > 0 ? slope / top : 0.0;
}

// Every mode's and lens's parameter objects, the context's and the lenses' alike.
std::vector<const nlohmann::json*> all_params(const app::Scene& sc) {
  std::vector<const nlohmann::json*> out;
  for (const auto& m : sc.modes) out.push_back(&m.params);
  for (const auto& l : sc.lenses) out.push_back(&l.params);
  return out;
}

}  // namespace

StorageChoice choose_storage(const app::Scene& sc, const scene::Volume& v, const scene::IndexMap& map,
                             render::Integrator integrator, bool float_resident) {
  StorageChoice c;
  if (v.type != scene::VoxelType::F32) {
    c.why = "integer data, stored exactly";
    return c;
  }
  if (integrator == render::Integrator::Exact) {
    c.why = "the exact integrator's accuracy (1e-7) needs float texels";
    return c;
  }
  const double e_map = kEps * relative_slope(map.points(), [](const scene::IndexPoint& p) { return p.f; });
  const double e_tf =
      kEps * relative_slope(sc.transfer_function.points(), [](const scene::TfPoint& p) { return p.rgba[3]; });
  if (e_map > 1e-5) {
    c.why = fmt::format("the index map's steepest piece turns R16's rounding into {:.2g} of its largest f (above 1e-5)", e_map);
    return c;
  }
  if (e_tf > 1e-4) {
    c.why = fmt::format("the transfer function's steepest piece turns R16's rounding into {:.2g} of its largest "
                        "opacity (above 1e-4)",
                        e_tf);
    return c;
  }
  double f_max = 0;
  for (const auto& p : map.points()) f_max = std::max(f_max, std::abs(p.f));
  const auto e = v.extent();
  const double d_max = f_max * std::sqrt(e[0] * e[0] + e[1] * e[1] + e[2] * e[2]);
  for (const auto* p : all_params(sc)) {
    if (p->contains("shear_voxels") && (*p)["shear_voxels"].is_number() && (*p)["shear_voxels"].get<double>() < 1.0) {
      c.why = fmt::format("a shear of {:g} voxel (below one voxel the dOPD is a difference in which R16's rounding "
                          "does not cancel)",
                          (*p)["shear_voxels"].get<double>());
      return c;
    }
    std::vector<double> lambdas;
    if (p->contains("wavelength") && (*p)["wavelength"].is_number()) lambdas.push_back((*p)["wavelength"].get<double>());
    if (p->contains("wavelength_points") && (*p)["wavelength_points"].is_array())
      for (const auto& q : (*p)["wavelength_points"])
        if (q.is_array() && q.size() == 3 && q[2].is_number()) lambdas.push_back(q[2].get<double>());
    for (double l : lambdas)
      if (l > 0 && e_map * d_max / l > 1e-3) {
        c.why = fmt::format("lambda {:g} with up to {:.3g} fringes: R16's rounding would move the phase by {:.2g} "
                            "fringe (above 1e-3)",
                            l, d_max / l, e_map * d_max / l);
        return c;
      }
  }
  const std::string allowed =
      fmt::format("R16's rounding is {:.2g} of the index map's largest f and {:.2g} of the transfer function's "
                  "largest opacity (limits 1e-5 and 1e-4); no sub-voxel shear, no fixed wavelength near 1e-3 fringe",
                  e_map, e_tf);
  if (float_resident) {
    c.why = "the float texels fit the device (R16 would be allowed: " + allowed +
            "; R16 filtering measured 17 % slower on lavapipe)";
    return c;
  }
  c.r16 = true;
  c.why = "the float texels would stream; " + allowed;
  return c;
}

}  // namespace interfero::app
