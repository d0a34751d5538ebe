#pragma once
// DICVR and DICVR-MW: differential-interference-contrast volume rendering (Nomarski). This header
// is both plugins' source; DICVR-MW takes wavelength_points instead of wavelength (see pcvr_mode.hpp).
//
//   I' = 2 mu cos^2(pi dd / lambda + phi / 2) + (1 - mu) I_dvr,
//   dd = integral of f(D(x)) - f(D(x + s)) ds along the ray pair (sheared-pair form, default), or
//   dd = OPD(x) - OPD(x + s) over the OPD image (the method's pixel-difference form, for comparison).
//
// Inputs:  the sheared-pair dOPD channel (or OPD) and, for mu < 1, DVR colour over this region.
// Outputs: RGBA in [0, 2]; EXR channel `dopd` in the volume's length unit; scalar `wavelength`.
// Parameters: shear_voxels (amount, voxels of the smallest spacing, default 1), shear_angle_deg
//             (counter-clockwise from the image's +x axis as seen on screen, default 45), form
//             ("sheared-pair" | "pixel-difference"), and the interference parameters (wavelength,
//             phase_rad = the bias, modulation, fringe_filter).
#include <interfero/modes/interference.hpp>
#include <interfero/modes/scene_channels.hpp>

#include "dicvr_shaders.hpp"

#include <cmath>

namespace interfero::modes {

using namespace interfero::mode;

template <bool MultiWavelength>
class DicvrMode final : public Mode {
 public:
  explicit DicvrMode(Params& p) : ip_(InterferenceParams::parse(p, MultiWavelength)) {
    shear_voxels_ = p.number("shear_voxels", 1.0);
    if (!std::isfinite(shear_voxels_) || std::abs(shear_voxels_) > 1e4)
      throw ParamError("$.shear_voxels: must be a finite amount of at most 1e4 voxels");
    angle_deg_ = p.number("shear_angle_deg", 45.0);
    if (!std::isfinite(angle_deg_)) throw ParamError("$.shear_angle_deg: must be finite");
    form_ = p.string("form", "sheared-pair");
    if (form_ != "sheared-pair" && form_ != "pixel-difference")
      throw ParamError("$.form: must be \"sheared-pair\" or \"pixel-difference\"");
  }

  void plan(const IfoFrameInfo& frame, Planner& planner) override {
    const bool need_dvr = ip_.modulation < 1.0;
    const double a = angle_deg_ * 3.14159265358979323846 / 180.0;
    const double amount = shear_voxels_ * frame.min_spacing;  // length units
    // Counter-clockwise on screen, whose rows go down: +angle turns from +x towards screen up (-down).
    const float right = float(amount * std::cos(a)), down = float(-amount * std::sin(a));
    unit_ = frame.length_unit ? frame.length_unit : "";
    std::vector<Channel> channels;
    IfoResource value = IFO_RESOURCE_NONE, dvr = IFO_RESOURCE_NONE;
    if (form_ == "sheared-pair") {
      channels.push_back(modes::dopd_channel(frame));
      if (need_dvr) channels.push_back(modes::dvr_color_channel(frame));
      const auto got = planner.cast(channels, frame.region, right, down);
      value = got[0];
      if (need_dvr) dvr = got[1];
    } else {
      channels.push_back(modes::opd_channel(frame));
      if (need_dvr) channels.push_back(modes::dvr_color_channel(frame));
      const auto got = planner.cast(channels, frame.region);
      if (need_dvr) dvr = got[1];
      const auto rect = region_pixels(frame);
      struct {
        float shear_px[4];
        int32_t region[4];
      } params = {{right / frame.pixel_size, down / frame.pixel_size, 0, 0}, {rect[0], rect[1], rect[2], rect[3]}};
      value = planner.add_pass(Pass("pixel_difference", dicvr_shaders::k_pixel_difference, dicvr_shaders::k_pixel_difference_name)
                                   .input(got[0])
                                   .output("dopd", IFO_FORMAT_R32F)
                                   .params(params))[0];
    }
    passes_.add(planner, frame, value, dvr, ip_);
    passes_.set_output(planner, ip_, value, "dopd", unit_);
  }

  static const char* schema() {
    static const std::string s = "[" + InterferenceParams::schema_items(MultiWavelength) + R"ifo(,
      {"name": "shear_voxels", "type": "number", "unit": "voxel", "range": [-1e4, 1e4], "default": 1, "ui": {"min": 0.01, "max": 5},
       "doc": "the shear's amount in voxels of the smallest spacing"},
      {"name": "shear_angle_deg", "type": "number", "unit": "deg", "default": 45, "ui": {"min": -180, "max": 180},
       "doc": "the shear's direction, counter-clockwise from the image's +x axis as seen on screen"},
      {"name": "form", "type": "choice", "choices": ["sheared-pair", "pixel-difference"], "default": "sheared-pair",
       "doc": "the sheared pair of rays (exact at sub-voxel shears) or the method's difference of OPD pixels"}])ifo";
    return s.c_str();
  }

  std::string describe() const override {
    auto j = ip_.describe();
    j["shear_voxels"] = shear_voxels_;
    j["shear_angle_deg"] = angle_deg_;
    j["form"] = form_;
    return j.dump();
  }

 private:
  InterferenceParams ip_;
  InterferencePasses passes_;
  double shear_voxels_ = 1.0, angle_deg_ = 45.0;
  std::string form_, unit_;
};

}  // namespace interfero::modes
