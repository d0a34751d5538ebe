// DVR: emission-absorption ray casting through the transfer function.
//
// Inputs:  channel dvr colour over this mode's region (from the host's shared ray loop).
// Outputs: RGBA (linear, premultiplied over the scene background), display range [0, 1].
// Parameters: none of its own; transfer function, step and background are the scene's, because
//             PCVR and DICVR composite over the very same DVR image.
#include <interfero/plugin/mode_helper.hpp>

namespace {

class DvrMode final : public interfero::mode::Mode {
 public:
  explicit DvrMode(interfero::mode::Params& /*params*/) {}

  void plan(const IfoFrameInfo& frame, interfero::mode::Planner& planner) override {
    IfoChannelNames names = planner.request(IFO_CHANNEL_DVR_COLOR, frame.region);
    color_ = names.dvr_color;
    planner.set_output(interfero::mode::Output(color_, 0.0f, 1.0f));
  }

  std::string describe() const override { return "{}"; }

 private:
  std::string color_;
};

}  // namespace

IFO_EXPORT_MODE(DvrMode, "dvr", "org.interfero.dvr", "Direct volume rendering (emission-absorption)", "1.0")
