// X-ray: a radiograph, transmission T = exp(-integral of kappa(D) ds) with an absorption map kappa of
// the normalised value. A channel the engine has never heard of, written only against the SDK: a
// piecewise-linear integrand (so the engine integrates it, skips where kappa is zero, and handles
// bricks and the slicer) and a store of its own (shaders/xray_store.glsl).
//
// Inputs:  its channel over the mode's region.
// Outputs: RGBA: rgb = 1 - T (bright where absorbed), alpha = T; display range [0, 1].
// Parameters: absorption [[v, kappa], ...] (v in [0, 1] ascending, kappa >= 0 per length unit of the
//             volume; default [[0.1, 0], [1, 0.05]]: nothing below 10 % of the range).
#include <interfero/plugin/mode_helper.hpp>

#include "xray_shaders.hpp"

#include <cmath>
#include <string>

namespace {

using namespace interfero::mode;

class XrayMode final : public Mode {
 public:
  explicit XrayMode(Params& p) {
    if (!p.has("absorption")) return;
    const auto& a = p.raw("absorption");
    if (!a.is_array() || a.empty() || a.size() > 64) throw ParamError("$.absorption: must be 1 to 64 points [v, kappa]");
    kappa_.clear();
    for (size_t i = 0; i < a.size(); ++i) {
      const std::string at = "$.absorption[" + std::to_string(i) + "]";
      if (!a[i].is_array() || a[i].size() != 2 || !a[i][0].is_number() || !a[i][1].is_number())
        throw ParamError(at + ": must be [v, kappa]");
      const float v = a[i][0].get<float>(), k = a[i][1].get<float>();
      if (!(v >= 0 && v <= 1) || (i > 0 && v < kappa_.back().v)) throw ParamError(at + ": v must lie in [0, 1], ascending");
      if (!(k >= 0) || !std::isfinite(k)) throw ParamError(at + ": kappa must be a non-negative number");
      kappa_.push_back({v, k});
    }
  }
  void plan(const IfoFrameInfo& frame, Planner& planner) override {
    const IfoResource color = planner.cast(Channel("org.interfero.example.xray.absorption")
                                               .map(kappa_)
                                               .store_glsl(xray_shaders::k_xray_store, xray_shaders::k_xray_store_name)
                                               .format(IFO_FORMAT_RGBA32F),
                                           frame.region);
    planner.set_output(Output(color, 0.0f, 1.0f));
  }
  static const char* schema() {
    return R"ifo([{"name": "absorption", "type": "map", "unit": "1/length", "default": [[0.1, 0], [1, 0.05]],
                "doc": "kappa(v): [v, kappa] points, v in [0, 1] ascending, kappa >= 0 per length unit"}])ifo";
  }
  std::string describe() const override {
    std::string j = "{\"absorption\": [";
    for (size_t i = 0; i < kappa_.size(); ++i)
      j += (i ? ", [" : "[") + std::to_string(kappa_[i].v) + ", " + std::to_string(kappa_[i].y) + "]";
    return j + "]}";
  }

 private:
  Map kappa_ = {{0.1f, 0.0f}, {1.0f, 0.05f}};
};

}  // namespace

IFO_EXPORT_MODE(XrayMode, "xray", "org.interfero.example.xray", "X-ray radiograph (SDK example)", "1.0")
