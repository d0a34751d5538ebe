#pragma once
// The channels every mode of the scene's optics shares, built the same way by each mode that asks
// (so the host computes each once: a lens and its context, PCVR over the DVR image):
//   dvr_color  emission-absorption colour through the scene's transfer function, over the
//              background (RGBA, premultiplied; combine "over", stops at the termination alpha)
//   opd        optical path difference d = integral of f(D) ds, f the scene's index map (length units)
//   dopd       the sheared pair's differential OPD: integral of f(D(x)) - f(D(x + s)) ds
#include <interfero/plugin/mode_helper.hpp>

namespace interfero::modes {

mode::Channel dvr_color_channel(const IfoFrameInfo& frame);
mode::Channel opd_channel(const IfoFrameInfo& frame);
mode::Channel dopd_channel(const IfoFrameInfo& frame);

}  // namespace interfero::modes
