#pragma once
// What one frame's images differ from another's (the same modes, size and camera) — their OPD and
// dOPD channels and their colour: how a coarse level of the pyramid is reported against full
// resolution (bench --levels, the viewer's refinement).
#include <string>
#include <vector>

#include <interfero/render/renderer.hpp>

namespace interfero::app {

struct ChannelDifference {
  std::string image, channel;  // the image's instance ("pcvr", "dicvr@lens1") and "opd" or "dopd"
  double max_rel = 0, rms_rel = 0;  // largest and RMS |difference|, as fractions of the reference's largest |value|
};

// Per image present in both (by position, same instance and size) and per opd/dopd channel read back
// in both; a reference channel that is zero everywhere is left out.
std::vector<ChannelDifference> opd_differences(const std::vector<render::ModeImage>& reference,
                                               const std::vector<render::ModeImage>& other);

// The largest and RMS |difference| of two images' linear RGBA values (0, 0 when either was not read
// back or their sizes differ).
struct ColourDifference {
  double max = 0, rms = 0;
};
ColourDifference colour_difference(const render::ModeImage& reference, const render::ModeImage& other);

}  // namespace interfero::app
