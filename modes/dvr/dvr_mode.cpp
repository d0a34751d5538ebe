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
    IfoOutputDesc out{};
    out.struct_size = sizeof(out);
    out.color_resource = color_.c_str();
    out.display_lo = 0.0f;
    out.display_hi = 1.0f;
    planner.set_output(out);
  }

  std::string describe() const override { return "{}"; }

 private:
  std::string color_;
};

}  // namespace

IFO_EXPORT_MODE(DvrMode, "dvr", "org.interfero.dvr", "Direct volume rendering (emission-absorption)", "1.0")
