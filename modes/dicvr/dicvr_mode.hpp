#pragma once
// DICVR and DICVR-MW: differential-interference-contrast volume rendering (Nomarski). This header
// is both plugins' source; DICVR-MW takes wavelength_points instead of wavelength (see pcvr_mode.hpp).
//
//   I' = 2 mu cos^2(pi dd / lambda + phi / 2) + (1 - mu) I_dvr,
//   dd = integral of f(D(x)) - f(D(x + s)) ds along the ray pair (sheared-pair form, default), or
//   dd = OPD(x) - OPD(x + s) over the OPD image (the method's pixel-difference form, for comparison).
//
// Inputs:  the sheared-pair dOPD channel (or OPD) and, for mu < 1, DVR colour over this region.
// Outputs: RGBA in [0, 2]; EXR channel `dopd` in the volume's length unit; scalars `wavelength`
//          (automatic) and `phase_rad` (an automatic phase), as PCVR's.
// Parameters: shear_voxels (amount, voxels of the smallest spacing, default 1), shear_angle_deg
//             (counter-clockwise from the image's +x axis as seen on screen, default 45), form
//             ("sheared-pair" | "pixel-difference"), grid_twin (default true: in an orthographic frame
//             whose shear is whole pixel steps the twin is the neighbouring pixel's own ray: one
//             cast, grid_difference.comp), and the interference parameters (wavelength, phase_rad =
//             the bias, modulation, fringe_filter).
#include <interfero/modes/interference.hpp>
#include <interfero/modes/scene_channels.hpp>

#include "dicvr_shaders.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <optional>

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
    if (p.has("grid_twin")) {
      const auto& g = p.raw("grid_twin");
      if (!g.is_boolean()) throw ParamError("$.grid_twin: must be true or false");
      grid_twin_ = g.get<bool>();
    }
  }

  // The sheared pair's twin is another pixel's own ray when every ray is parallel and the shear is a
  // whole number of pixel steps (an axis view with a shear of whole voxels along an image axis): then
  // k, that number along image x and y. Not over a circular lens (its rectangle's corners cast no ray).
  std::optional<std::array<int, 2>> grid_shift(const IfoFrameInfo& frame, double right, double down) const {
    if (!grid_twin_ || form_ != "sheared-pair") return std::nullopt;
    if (frame.struct_size < offsetof(IfoFrameInfo, pixel_step) + sizeof(frame.pixel_step) || !frame.orthographic)
      return std::nullopt;
    if (frame.region.kind == IFO_REGION_CIRCLE || !(frame.pixel_step[0] > 0) || !(frame.pixel_step[1] > 0))
      return std::nullopt;
    const double kx = right / frame.pixel_step[0], ky = down / frame.pixel_step[1];
    const double rx = std::round(kx), ry = std::round(ky);
    if (std::abs(kx - rx) > 1e-6 || std::abs(ky - ry) > 1e-6 || (rx == 0 && ry == 0)) return std::nullopt;
    const auto rect = region_pixels(frame);
    if (std::abs(rx) >= rect[2] - rect[0] || std::abs(ry) >= rect[3] - rect[1]) return std::nullopt;
    return std::array<int, 2>{int(rx), int(ry)};
  }

  void plan(const IfoFrameInfo& frame, Planner& planner) override {
    const bool need_dvr = ip_.modulation < 1.0;
    const double a = angle_deg_ * 3.14159265358979323846 / 180.0;
    const double amount = shear_voxels_ * frame.min_spacing;  // length units
    // Counter-clockwise on screen, whose rows go down: +angle turns from +x towards screen up (-down).
    const float right = float(amount * std::cos(a)), down = float(-amount * std::sin(a));
    unit_ = frame.length_unit ? frame.length_unit : "";
    IfoResource value = IFO_RESOURCE_NONE, dvr = IFO_RESOURCE_NONE;
    const auto k = grid_shift(frame, amount * std::cos(a), -amount * std::sin(a));
    used_grid_ = k.has_value();
    // The channel the ray cast carries: the sheared pair's dOPD, or (the grid's twin, the method's
    // pixel difference) the OPD, which a pass then differences.
    const bool pair = form_ == "sheared-pair" && !k;
    std::vector<Channel> channels = {pair ? modes::dopd_channel(frame) : modes::opd_channel(frame)};
    if (need_dvr) channels.push_back(modes::dvr_color_channel(frame));
    const auto got = pair ? planner.cast(channels, frame.region, right, down) : planner.cast(channels, frame.region);
    if (need_dvr) dvr = got[1];
    const auto rect = region_pixels(frame);
    if (pair) {
      value = got[0];
    } else if (k) {
      // The OPD cast is shared with a PCVR over the same region; the pair only over the bands where
      // p + k leaves the region (one pixel wider than needed: the host rounds regions outward).
      const float w = float(frame.width), h = float(frame.height);
      auto band = [&](bool along_x) -> IfoResource {
        const int kk = along_x ? (*k)[0] : (*k)[1];
        if (kk == 0) return got[0];
        const int lo = along_x ? rect[0] : rect[1], hi = along_x ? rect[2] : rect[3];
        const int b0 = kk > 0 ? std::max(lo, hi - kk - 1) : lo, b1 = kk > 0 ? hi : std::min(hi, lo - kk + 1);
        IfoRegion r{IFO_REGION_RECT, float(rect[0]) / w, float(rect[1]) / h, float(rect[2]) / w, float(rect[3]) / h, 0};
        if (along_x) r.x0 = float(b0) / w, r.x1 = float(b1) / w;
        else r.y0 = float(b0) / h, r.y1 = float(b1) / h;
        return planner.cast({modes::dopd_channel(frame)}, r, right, down)[0];
      };
      const IfoResource band_x = band(true), band_y = band(false);
      struct {
        int32_t k[4];
        int32_t region[4];
      } params = {{(*k)[0], (*k)[1], 0, 0}, {rect[0], rect[1], rect[2], rect[3]}};
      value = planner.add_pass(Pass("grid_difference", dicvr_shaders::k_grid_difference, dicvr_shaders::k_grid_difference_name)
                                   .input(got[0])
                                   .input(band_x)
                                   .input(band_y)
                                   .output("dopd", IFO_FORMAT_RGBA32F)
                                   .params(params))[0];
    } else {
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
      {"name": "shear_voxels", "label": "shear", "type": "number", "unit": "voxel", "range": [-1e4, 1e4], "default": 1, "ui": {"min": 0.01, "max": 5},
       "doc": "the shear's amount in voxels of the smallest spacing"},
      {"name": "shear_angle_deg", "label": "shear angle", "type": "number", "unit": "deg", "range": [-36000, 36000], "default": 45, "ui": {"min": -180, "max": 180},
       "doc": "the shear's direction, counter-clockwise from the image's +x axis as seen on screen"},
      {"name": "form", "label": "DIC form", "type": "choice", "choices": ["sheared-pair", "pixel-difference"], "default": "sheared-pair",
       "doc": "the sheared pair of rays (exact at sub-voxel shears) or the method's difference of OPD pixels"},
      {"name": "grid_twin", "label": "grid twin", "type": "bool", "default": true,
       "doc": "sheared pair: where every ray is parallel and the shear is whole pixel steps, take the twin from the neighbouring pixel's own ray (the same rays, one cast)"}])ifo";
    return s.c_str();
  }

  std::string describe() const override {
    auto j = ip_.describe();
    j["shear_voxels"] = shear_voxels_;
    j["shear_angle_deg"] = angle_deg_;
    j["form"] = form_;
    j["grid_twin"] = grid_twin_;
    // What the last frame did (the twin from the pixel grid, or a second ray a sample).
    j["twin"] = form_ != "sheared-pair" ? "none" : used_grid_ ? "pixel grid" : "sheared ray";
    return j.dump();
  }

 private:
  InterferenceParams ip_;
  InterferencePasses passes_;
  double shear_voxels_ = 1.0, angle_deg_ = 45.0;
  bool grid_twin_ = true, used_grid_ = false;
  std::string form_, unit_;
};

}  // namespace interfero::modes
