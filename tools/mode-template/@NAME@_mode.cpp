// @NAME@: a new Interfero mode, made from tools/mode-template by tools/new-mode.
//
// As it comes, it declares one ray-cast channel (shaders/@NAME@_channel.glsl: the mean value along
// each ray), which the engine splices into its fused ray loop, and tints it in a pass of its own
// (shaders/@NAME@.comp). Change what the channel integrates and what the pass computes; see
// docs/writing-a-mode.md.
//
// Inputs:  its channel over the mode's region.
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
    using interfero::mode::Channel;
    // No empty map: every cell counts, because the path length adds up in empty space too.
    const IfoResource mean = planner.cast(Channel("org.example.@NAME@.mean", @ID@_shaders::k_@ID@_channel,
                                                  @ID@_shaders::k_@ID@_channel_name)
                                              .state(2)
                                              .format(IFO_FORMAT_RGBA32F),
                                          frame.region);
    const float params[4] = {tint_[0], tint_[1], tint_[2], 0.0f};
    const IfoResource color = planner.add_pass(interfero::mode::Pass("tint", @ID@_shaders::k_@ID@, @ID@_shaders::k_@ID@_name)
                                                   .input(mean)
                                                   .output("color", IFO_FORMAT_RGBA32F)
                                                   .params(params))[0];
    planner.set_output(interfero::mode::Output(color, 0.0f, 1.0f));
  }

  // The parameters as the tools see them (--param @NAME@.tint=[1,0.5,0.5], the viewer's panel).
  static const char* schema() {
    return R"ifo([{"name": "tint", "type": "color", "default": [1, 0.8, 0.6], "doc": "the tint [r, g, b], each in [0, 1]"}])ifo";
  }

  std::string describe() const override {
    return "{\"tint\": [" + std::to_string(tint_[0]) + ", " + std::to_string(tint_[1]) + ", " +
           std::to_string(tint_[2]) + "]}";
  }

 private:
  std::array<float, 3> tint_{1.0f, 0.8f, 0.6f};
};

}  // namespace

IFO_EXPORT_MODE(Mode, "@NAME@", "org.example.@NAME@", "@NAME@ (from the Interfero mode template)", "0.1")
