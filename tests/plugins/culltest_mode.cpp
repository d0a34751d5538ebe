// A test mode with passes of its own: "invert" (read, so it runs) and "unused" (nothing reads it,
// so the graph must cull it). Parameter "gain" scales the inverted colour; "throw_in_create" checks
// that an exception in the mode never crosses the C boundary; "refuse" ("channel", "pass" or
// "malformed-channel", "output") makes a request the host must refuse: a non-finite shear (an input
// error), a malformed channel, a pass without outputs, an output without a colour resource (internal
// errors). Its DVR input is the scene's DVR colour channel (modes/optics), as the DVR mode asks for it.
#include <interfero/modes/scene_channels.hpp>

#include <cmath>
#include <stdexcept>

namespace {

const char* kInvert = R"(#version 450
layout(local_size_x = 8, local_size_y = 8) in;
layout(set = 0, binding = 0) uniform sampler2D in_color;
layout(set = 0, binding = 1, rgba32f) uniform writeonly image2D out_color;
layout(set = 0, binding = 15, std140) uniform Params { vec4 gain; } P;
void main() {
  ivec2 px = ivec2(gl_GlobalInvocationID.xy);
  if (px.x >= IFO_WIDTH || px.y >= IFO_HEIGHT) return;
  vec4 c = texelFetch(in_color, px, 0);
  imageStore(out_color, px, vec4(P.gain.x * (1.0 - c.rgb), 1.0));
}
)";

class CullTestMode final : public interfero::mode::Mode {
 public:
  explicit CullTestMode(interfero::mode::Params& p) {
    gain_ = float(p.number("gain", 1.0));
    if (p.has("throw_in_create")) {
      p.raw("throw_in_create");
      throw std::runtime_error("culltest was asked to throw");
    }
    if (gain_ < 0) throw interfero::mode::ParamError("$.gain: must not be negative");
    refuse_ = p.string("refuse", "");
  }
  void plan(const IfoFrameInfo& frame, interfero::mode::Planner& planner) override {
    if (refuse_ == "channel")  // a twin channel with a non-finite shear: the user's mistake
      planner.cast({interfero::mode::Channel("org.interfero.test.twin").map({{0, 0}, {1, 1}}).flags(IFO_CHANNEL_TWIN)},
                   frame.region, std::nanf(""), 0.0f);
    if (refuse_ == "malformed-channel")  // "over" with one float of state: the mode's mistake
      planner.cast(interfero::mode::Channel("org.interfero.test.bad", "x", "bad.glsl").combine(IFO_COMBINE_OVER),
                   frame.region);
    if (refuse_ == "pass") planner.add_pass(interfero::mode::Pass("empty", kInvert, "culltest_invert.comp"));
    if (refuse_ == "output") {
      planner.set_output(interfero::mode::Output(IFO_RESOURCE_NONE, 0, 1));
    }
    const IfoResource dvr = planner.cast(interfero::modes::dvr_color_channel(frame), frame.region);
    IfoResource invert = IFO_RESOURCE_NONE;
    for (const char* pass_name : {"invert", "unused"}) {
      float params[4] = {gain_, 0, 0, 0};
      const auto out = planner.add_pass(interfero::mode::Pass(pass_name, kInvert, "culltest_invert.comp")
                                            .input(dvr)
                                            .output(pass_name, IFO_FORMAT_RGBA32F)
                                            .params(params));
      if (std::string(pass_name) == "invert") invert = out[0];
    }
    planner.set_output(interfero::mode::Output(invert, 0, 1));
  }
  std::string describe() const override { return "{\"gain\": " + std::to_string(gain_) + "}"; }

 private:
  float gain_ = 1;
  std::string refuse_;
};

}  // namespace

IFO_EXPORT_MODE(CullTestMode, "culltest", "org.interfero.test.culltest", "Test mode: inverts DVR", "1.0")
