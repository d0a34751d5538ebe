// Gradient: a schlieren-like illustration, a channel mode. Along each ray its channel integrates
// the density gradient's component perpendicular to the view, and stores its direction in the
// image plane as hue and its magnitude as brightness -- what a schlieren or knife-edge image shows
// of a refractive specimen, without the knife. It reads the volume half a voxel around each sample
// (its declared neighbourhood), which bricks hold beyond their cuts.
//
// Inputs:  its channel over the mode's region. Outputs: RGBA, display range [0, 1].
// Parameters: gain (brightness per unit of integrated gradient, relative to the box depth; default 4).
#include <interfero/plugin/mode_helper.hpp>

#include "gradient_shaders.hpp"

#include <cmath>
#include <string>

namespace {

using namespace interfero::mode;

class GradientMode final : public Mode {
 public:
  explicit GradientMode(Params& p) {
    gain_ = float(p.number("gain", 4.0));
    if (!(gain_ > 0) || !std::isfinite(gain_)) throw ParamError("$.gain: must be a positive number");
  }
  void plan(const IfoFrameInfo& frame, Planner& planner) override {
    const float depth = frame.volume_extent[2] > 0 ? frame.volume_extent[2] : 1.0f;
    const float params[3][4] = {{frame.camera_right[0], frame.camera_right[1], frame.camera_right[2], 0},
                                {frame.camera_down[0], frame.camera_down[1], frame.camera_down[2], 0},
                                {0.5f * frame.min_spacing, gain_ / depth, 0, 0}};
    const IfoResource color = planner.cast(Channel("org.interfero.example.gradient", gradient_shaders::k_gradient_channel,
                                                   gradient_shaders::k_gradient_channel_name)
                                               .state(2)
                                               .format(IFO_FORMAT_RGBA32F)
                                               .params(params)
                                               .neighbourhood(0.5f)
                                               .empty({{0, 0}, {1, 1}}),  // all zero: no gradient
                                           frame.region);
    planner.set_output(Output(color, 0.0f, 1.0f));
  }
  std::string describe() const override { return "{\"gain\": " + std::to_string(gain_) + "}"; }
  static const char* schema() {
    return R"ifo([{"name": "gain", "type": "number", "positive": true, "default": 4, "ui": {"min": 0.1, "max": 50, "log": true},
                "doc": "brightness per unit of integrated gradient, relative to the box depth"}])ifo";
  }

 private:
  float gain_ = 4;
};

}  // namespace

IFO_EXPORT_MODE(GradientMode, "gradient", "org.interfero.example.gradient", "Gradient illustration (SDK example)", "2.0")
