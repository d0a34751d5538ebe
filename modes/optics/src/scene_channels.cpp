#include <interfero/modes/scene_channels.hpp>

#include "optics_shaders.hpp"

#include <string>
#include <vector>

namespace interfero::modes {

mode::Channel dvr_color_channel(const IfoFrameInfo& frame) {
  struct V4 {
    float x, y, z, w;
  };
  std::vector<V4> params;
  const IfoTfPoint* pts = frame.transfer_function;
  const uint32_t n = frame.transfer_function_count;
  params.push_back(n ? V4{pts[0].r, pts[0].g, pts[0].b, pts[0].a} : V4{0, 0, 0, 0});
  params.push_back({frame.background[0], frame.background[1], frame.background[2], 1.0f});
  mode::Map opacity;
  int segments = 0;
  for (uint32_t i = 0; i < n; ++i) opacity.push_back({pts[i].v, pts[i].a > 0 ? pts[i].a : 0.0f});
  // Flat segments add nothing to the sum of ramps: leave them out of the shader's loop.
  for (uint32_t i = 0; i + 1 < n; ++i) {
    const IfoTfPoint &a = pts[i], &b = pts[i + 1];
    if (a.r == b.r && a.g == b.g && a.b == b.b && a.a == b.a) continue;
    const double dt = double(b.v) - double(a.v);
    params.push_back({b.r - a.r, b.g - a.g, b.b - a.b, b.a - a.a});
    params.push_back({a.v, dt > 0 ? float(1.0 / dt) : 3.0e38f, 0, 0});
    ++segments;
  }
  const std::string source = "#define DVR_TF_SEGMENTS " + std::to_string(segments) + "\n" +
                             optics_shaders::k_dvr_color + "\n#undef DVR_TF_SEGMENTS\n";
  return mode::Channel("org.interfero.dvr.color", source, optics_shaders::k_dvr_color_name)
      .combine(IFO_COMBINE_OVER)
      .state(4)
      .format(IFO_FORMAT_RGBA32F)
      .params_bytes(params.data(), params.size() * sizeof(V4))
      .empty(opacity);
}

// Both carry their compensated sum out of the loop (x: the OPD rounded to float, y: the rest):
// the interference pass forms d / lambda from both, so a thick specimen keeps its fringe phase.
mode::Channel opd_channel(const IfoFrameInfo& frame) {
  return mode::Channel("org.interfero.opd")
      .map(mode::index_map(frame))
      .flags(IFO_CHANNEL_COMPENSATED_OUTPUT)
      .format(IFO_FORMAT_RGBA32F);
}

mode::Channel dopd_channel(const IfoFrameInfo& frame) {
  return mode::Channel("org.interfero.dopd")
      .map(mode::index_map(frame))
      .flags(IFO_CHANNEL_TWIN | IFO_CHANNEL_COMPENSATED_OUTPUT)
      .format(IFO_FORMAT_RGBA32F);
}

}  // namespace interfero::modes
