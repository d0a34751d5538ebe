// MIP: maximum-intensity projection, a mode with its own ray loop (the host's channels do not
// cover it). Its one pass reads the volume itself (an input named "volume") and the frame's rays
// (ifo_frame.glsl) and keeps the largest normalised value along each ray.
//
// Inputs:  the volume. Outputs: RGBA grey, display range [0, 1]; EXR channel `max` (normalised value).
// Parameters: step_voxels (sampling step, voxels of the smallest spacing, default 0.5).
#include <interfero/plugin/mode_helper.hpp>

#include "mip_shaders.hpp"

#include <string>

namespace {

class MipMode final : public interfero::mode::Mode {
 public:
  explicit MipMode(interfero::mode::Params& p) {
    step_ = float(p.number("step_voxels", 0.5));
    if (!(step_ > 0.01f && step_ <= 16.0f)) throw interfero::mode::ParamError("$.step_voxels: must lie in (0.01, 16]");
  }
  void plan(const IfoFrameInfo& frame, interfero::mode::Planner& planner) override {
    color_ = std::string(frame.instance) + ".color";
    max_ = std::string(frame.instance) + ".max";
    const float params[4] = {step_ * frame.min_spacing, 0, 0, 0};
    planner.add_pass(interfero::mode::Pass("mip", mip_shaders::k_mip, mip_shaders::k_mip_name)
                         .input("volume")  // the volume itself: a sampler3D
                         .output(color_, IFO_FORMAT_RGBA32F)
                         .output(max_, IFO_FORMAT_R32F)
                         .params(params));
    planner.set_output(interfero::mode::Output(color_, 0.0f, 1.0f).extra(max_, "max", "normalised value"));
  }
  std::string describe() const override { return "{\"step_voxels\": " + std::to_string(step_) + "}"; }

 private:
  float step_ = 0.5f;
  std::string color_, max_;
};

}  // namespace

IFO_EXPORT_MODE(MipMode, "mip", "org.interfero.example.mip", "Maximum-intensity projection (SDK example)", "1.0")
