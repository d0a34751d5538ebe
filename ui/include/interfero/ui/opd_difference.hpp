#pragma once
// What one frame's OPD and dOPD images differ from another's (the same modes, size and camera):
// how a coarse level of the pyramid is reported against full resolution (bench --levels, the
// viewer's refinement).
#include <string>
#include <vector>

#include <interfero/render/renderer.hpp>

namespace interfero::ui {

struct ChannelDifference {
  std::string image, channel;  // the image's instance ("pcvr", "dicvr@lens1") and "opd" or "dopd"
  double max_rel = 0, rms_rel = 0;  // largest and RMS |difference|, as fractions of the reference's largest |value|
};

// Per image present in both (by position, same instance and size) and per opd/dopd channel read back
// in both; a reference channel that is zero everywhere is left out.
std::vector<ChannelDifference> opd_differences(const std::vector<render::ModeImage>& reference,
                                               const std::vector<render::ModeImage>& other);

}  // namespace interfero::ui
