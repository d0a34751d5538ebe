// DVR: emission-absorption ray casting through the transfer function.
//
// Inputs:  the scene's DVR colour channel over this mode's region (modes/optics: one channel
//          "over" the transfer function's samples, stopping at the termination alpha).
// Outputs: RGBA (linear, premultiplied over the scene background), display range [0, 1].
// Parameters: none of its own; transfer function, step and background are the scene's, because
//             PCVR and DICVR composite over the very same DVR image.
#include <interfero/modes/scene_channels.hpp>

namespace {

class DvrMode final : public interfero::mode::Mode {
 public:
  explicit DvrMode(interfero::mode::Params& /*params*/) {}

  void plan(const IfoFrameInfo& frame, interfero::mode::Planner& planner) override {
    const IfoResource color = planner.cast(interfero::modes::dvr_color_channel(frame), frame.region);
    planner.set_output(interfero::mode::Output(color, 0.0f, 1.0f));
  }

  std::string describe() const override { return "{}"; }
  static const char* schema() { return "[]"; }
};

}  // namespace

IFO_EXPORT_MODE(DvrMode, "dvr", "org.interfero.dvr", "Direct volume rendering (emission-absorption)", "1.0")
