#pragma once
// The fringe phase's last meaningful digit: an OPD (or dOPD) is a sum of float pieces, good to about
// 1e-7 of itself (docs/numerics.md), so past d / lambda = 2^22 its fringe phase is uncertain by a
// whole fringe. Warns once a process, naming the mode and the ratio.
#include <interfero/render/renderer.hpp>

namespace interfero::app {

// The largest |d| / lambda of a mode image's value channel (opd or dopd, both words) against its
// wavelength (the `wavelength` scalar, its parameters' `wavelength`, or the `wavelength` channel
// per pixel); 0 when the image has no such channel.
double max_fringe_order(const render::ModeImage& img);
void warn_if_phase_lost(const render::ModeImage& img);

}  // namespace interfero::app
