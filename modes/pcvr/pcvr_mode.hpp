#pragma once
// PCVR and PCVR-MW: phase-contrast volume rendering (this header is both plugins' source; the
// multi-wavelength variant differs only in where lambda comes from).
//
//   I' = 2 mu cos^2(pi d / lambda + phi / 2) + (1 - mu) I_dvr,   d = integral of f(D) ds (OPD)
//
// Inputs:  channels OPD and (for mu < 1) DVR colour over this mode's region.
// Outputs: RGBA in [0, 1 + mu] (the display range); EXR channel `opd` in the volume's length unit;
//          the automatic wavelength as the scalar `wavelength`, and with phase_rad "auto" the phase
//          in use as the scalar `phase_rad` (a viewer shows both, and starts from them when the
//          user takes over).
// Parameters: wavelength (length units, or "auto"), phase_rad, modulation, fringe_filter,
//             fringe_footprint_px (see interfero/modes/interference.hpp for units, defaults and why).
// PCVR-MW: wavelength_points [[x, y, lambda], ...] (normalised image coordinates, length units)
//          instead of wavelength; lambda(x) is interpolated over the screen with the method's weights
//          and the EXR carries the `wavelength` channel; an automatic phase is one phi for the
//          image, at the geometric mean of the points' lambda (one phase plate).
#include <interfero/modes/interference.hpp>
#include <interfero/modes/scene_channels.hpp>

namespace interfero::modes {

using namespace interfero::mode;

template <bool MultiWavelength>
class PcvrMode final : public Mode {
 public:
  explicit PcvrMode(Params& p) : ip_(InterferenceParams::parse(p, MultiWavelength)) {}

  void plan(const IfoFrameInfo& frame, Planner& planner) override {
    const bool need_dvr = ip_.modulation < 1.0;
    std::vector<Channel> channels = {modes::opd_channel(frame)};
    if (need_dvr) channels.push_back(modes::dvr_color_channel(frame));
    const auto got = planner.cast(channels, frame.region);
    const IfoResource opd = got[0], dvr = need_dvr ? got[1] : IFO_RESOURCE_NONE;
    unit_ = frame.length_unit ? frame.length_unit : "";
    passes_.add(planner, frame, opd, dvr, ip_);
    passes_.set_output(planner, ip_, opd, "opd", unit_);
  }

  std::string describe() const override { return ip_.describe().dump(); }
  static const char* schema() {
    static const std::string s = "[" + InterferenceParams::schema_items(MultiWavelength) + "]";
    return s.c_str();
  }

 private:
  InterferenceParams ip_;
  InterferencePasses passes_;
  std::string unit_;
};

}  // namespace interfero::modes
