// @NAME@: a new Interfero mode, made from tools/mode-template by tools/new-mode.
//
// As it comes, it takes the DVR colour channel from the host's shared ray loop and tints it in a
// pass of its own (shaders/@NAME@.comp). Change what it asks for (IFO_CHANNEL_OPD, IFO_CHANNEL_DOPD
// with a shear) and what its pass computes; see docs/writing-a-mode.md.
//
// Inputs:  DVR colour over the mode's region.
// Outputs: RGBA, display range [0, 1].
// Parameters: tint [r, g, b] in [0, 1] (default [1, 0.8, 0.6]).
#include <interfero/plugin/mode_helper.hpp>

#include "@ID@_shaders.hpp"

#include <array>
#include <string>

namespace {

class Mode final : public interfero::mode::Mode {
 public:
  explicit Mode(interfero::mode::Params& p) {
    if (p.has("tint")) {
      const auto& t = p.raw("tint");
      if (!t.is_array() || t.size() != 3) throw interfero::mode::ParamError("$.tint: must be [r, g, b]");
      for (int i = 0; i < 3; ++i) {
        if (!t[i].is_number() || t[i].get<double>() < 0 || t[i].get<double>() > 1)
          throw interfero::mode::ParamError("$.tint: each component must lie in [0, 1]");
        tint_[i] = t[i].get<float>();
      }
    }
  }

  void plan(const IfoFrameInfo& frame, interfero::mode::Planner& planner) override {
    IfoChannelNames names = planner.request(IFO_CHANNEL_DVR_COLOR, frame.region);
    dvr_ = names.dvr_color;
    out_ = std::string(frame.instance) + ".color";  // every resource starts with the instance name
    const float params[4] = {tint_[0], tint_[1], tint_[2], 0.0f};
    planner.add_pass(interfero::mode::Pass("tint", @ID@_shaders::k_@ID@, @ID@_shaders::k_@ID@_name)
                         .input(dvr_)
                         .output(out_, IFO_FORMAT_RGBA32F)
                         .params(params));
    planner.set_output(interfero::mode::Output(out_, 0.0f, 1.0f));
  }

  std::string describe() const override {
    return "{\"tint\": [" + std::to_string(tint_[0]) + ", " + std::to_string(tint_[1]) + ", " +
           std::to_string(tint_[2]) + "]}";
  }

 private:
  std::array<float, 3> tint_{1.0f, 0.8f, 0.6f};
  std::string dvr_, out_;
};

}  // namespace

IFO_EXPORT_MODE(Mode, "@NAME@", "org.example.@NAME@", "@NAME@ (from the Interfero mode template)", "0.1")
