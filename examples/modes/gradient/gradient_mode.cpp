// Gradient: a schlieren-like illustration. Along each ray it integrates the density gradient's
// component perpendicular to the view (central differences of the trilinear field), then shows its
// direction in the image plane as hue and its magnitude as brightness — what a schlieren or
// knife-edge image shows of a refractive specimen, without the knife.
//
// Inputs:  the volume. Outputs: RGBA, display range [0, 1].
// Parameters: gain (brightness per unit of integrated gradient, default 4), step_voxels (default 1).
#include <interfero/plugin/mode_helper.hpp>

#include "gradient_shaders.hpp"

#include <string>

namespace {

class GradientMode final : public interfero::mode::Mode {
 public:
  explicit GradientMode(interfero::mode::Params& p) {
    gain_ = float(p.number("gain", 4.0));
    step_ = float(p.number("step_voxels", 1.0));
    if (!(gain_ > 0)) throw interfero::mode::ParamError("$.gain: must be positive");
    if (!(step_ > 0.01f && step_ <= 16.0f)) throw interfero::mode::ParamError("$.step_voxels: must lie in (0.01, 16]");
  }
  void plan(const IfoFrameInfo& frame, interfero::mode::Planner& planner) override {
    color_ = std::string(frame.instance) + ".color";
    const float params[4] = {step_ * frame.min_spacing, gain_ / (frame.volume_extent[2] > 0 ? frame.volume_extent[2] : 1.0f),
                             frame.min_spacing, 0};
    planner.add_pass(interfero::mode::Pass("gradient", gradient_shaders::k_gradient, gradient_shaders::k_gradient_name)
                         .input("volume")
                         .output(color_, IFO_FORMAT_RGBA32F)
                         .params(params));
    planner.set_output(interfero::mode::Output(color_, 0.0f, 1.0f));
  }
  std::string describe() const override {
    return "{\"gain\": " + std::to_string(gain_) + ", \"step_voxels\": " + std::to_string(step_) + "}";
  }

 private:
  float gain_ = 4, step_ = 1;
  std::string color_;
};

}  // namespace

IFO_EXPORT_MODE(GradientMode, "gradient", "org.interfero.example.gradient", "Gradient illustration (SDK example)", "1.0")
