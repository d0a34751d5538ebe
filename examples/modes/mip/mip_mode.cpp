// MIP: maximum-intensity projection, a channel mode. Its channel offers each sample's normalised
// value and combines with "max", so the engine's fused ray loop computes it -- on bricked volumes,
// inside the slicer's slab, with empty-space skipping -- and one pass of its own shows it in grey.
//
// Inputs:  its channel `org.interfero.example.mip.max` over the mode's region.
// Outputs: RGBA grey, display range [0, 1]; EXR channel `max` (normalised value).
// Parameters: none (the step is the scene's).
#include <interfero/plugin/mode_helper.hpp>

#include "mip_shaders.hpp"

namespace {

using namespace interfero::mode;

class MipMode final : public Mode {
 public:
  explicit MipMode(Params& /*p*/) {}
  void plan(const IfoFrameInfo& frame, Planner& planner) override {
    // Empty where the value is 0 over a whole cell: a maximum of zeros stores 0 anyway.
    const IfoResource max = planner.cast(Channel("org.interfero.example.mip.max", mip_shaders::k_mip_channel,
                                                 mip_shaders::k_mip_channel_name)
                                             .combine(IFO_COMBINE_MAX)
                                             .empty({{0, 0}, {1, 1}}),
                                         frame.region);
    const IfoResource color =
        planner.add_pass(Pass("grey", mip_shaders::k_grey, mip_shaders::k_grey_name).input(max).output("color", IFO_FORMAT_RGBA32F))[0];
    planner.set_output(Output(color, 0.0f, 1.0f).extra(max, "max", "normalised value"));
  }
  std::string describe() const override { return "{}"; }
  static const char* schema() { return "[]"; }
};

}  // namespace

IFO_EXPORT_MODE(MipMode, "mip", "org.interfero.example.mip", "Maximum-intensity projection (SDK example)", "2.0")
