#pragma once
// Shared pieces for interference modes (PCVR, DICVR and their variants), mode-side and header-only:
// the optical parameters with their defaults and checks, and the passes that turn an OPD-like image
// (length units) into the interference image:
//   [autorange]   robust_range.glsl, one pass for either or both: the automatic lambda, 4 * (P99 - P1)
//                 of the value over the mode's region, and the automatic phase's midpoint of P1..P99
//                 over the pixels whose value is not 0
//   interfere     interfere_pass.glsl: I' = 2 mu cos^2(pi d/lambda + phi/2) + (1 - mu) I_dvr
// The shaders live in modes/optics/shaders/; the build puts them beside the engine's in the shader
// folder the host compiles from (so a hot-reload folder can replace them too).

#include <interfero/optics/white_light.hpp>
#include <interfero/plugin/mode_helper.hpp>
#include <interfero/plugin/region_pixels.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <optional>
#include <string>
#include <vector>

namespace interfero::mode {

struct InterferenceParams {
  // Wavelength in the volume's length unit; empty = "auto" (the OPD range spans about lambda/4).
  std::optional<double> wavelength;
  // Phase-plate offset phi (rad). Default pi/2, Zernike's quarter-wave plate: the response to a small
  // OPD is then linear (I = mu (1 - sin(2 pi d/lambda)) + ...), not quadratic as at phi = 0.
  double phase_rad = 1.5707963267948966;
  // "auto": phi per pixel such that the specimen's OPD midpoint (pixels whose value is not 0: above
  // the medium's, with the medium-referenced index map) sits where the cosine is steepest.
  bool auto_phase = false;
  // Modulation mu in [0, 1]: the interference image's weight against the DVR image. Default 0.5:
  // equal weight, so the fringes carry the phase while the DVR keeps the absorbing structure legible;
  // at mu = 1 the DVR pass is not needed and the graph culls it.
  double modulation = 0.5;
  // Pixel-box fringe attenuation (fringes finer than a pixel fade to their mean instead of aliasing).
  bool fringe_filter = true;
  // The averaging box in pixels. 1 is the detector pixel (the physical model: what a camera with
  // that pixel size records; fringes between Nyquist and twice Nyquist keep up to 64 % of their
  // contrast). 2 band-limits at Nyquist: every fringe finer than two pixels fades to its mean.
  double fringe_footprint_px = 1.0;
  // The two beams' amplitude ratio t in [0, 1] (a phase ring's transmittance): I = 2 (1 + t^2 +
  // 2 t cos delta) / (1 + t)^2, the method's Eq. 2 with unequal beams, normalised so that its maximum
  // stays 2; t = 1 is the equal-beam form, t = 0 no interference (I = 2).
  double amplitude_ratio = 1.0;
  // DIC bias retardation (de Senarmont compensation), length units: phi = 2 pi bias / lambda at
  // each pixel's lambda, so it differs from a fixed phi wherever lambda varies. Exclusive with phase_rad.
  std::optional<double> bias_retardation;
  // White light (optics/white_light.hpp): "monochromatic" (lambda), or "D65" / "A": the intensity
  // summed over 380-780 nm under that illuminant, the OPD a real retardation of nm_per_unit nm per
  // length unit; crossed_polars: sin^2(pi Gamma / lambda), the Michel-Levy chart, instead of the
  // mode's two-beam form.
  std::string spectrum = "monochromatic";
  double nm_per_unit = 0.0;
  bool crossed_polars = false;
  bool white() const { return spectrum != "monochromatic"; }
  // Multi-wavelength variants: control points (x, y normalised image coordinates, lambda length units).
  bool multi_wavelength = false;
  std::vector<std::array<double, 3>> wavelength_points;

  static InterferenceParams parse(Params& p, bool multi_wavelength = false) {
    InterferenceParams ip;
    ip.multi_wavelength = multi_wavelength;
    if (multi_wavelength) {
      if (p.has("wavelength"))
        throw ParamError("$.wavelength: a multi-wavelength mode takes \"wavelength_points\" instead");
      if (!p.has("wavelength_points"))
        throw ParamError("$.wavelength_points: needs at least one control point [x, y, lambda] (normalised x, y)");
      const auto& pts = p.raw("wavelength_points");
      if (!pts.is_array() || pts.empty())
        throw ParamError("$.wavelength_points: needs at least one control point [x, y, lambda] (normalised x, y)");
      if (pts.size() > 32) throw ParamError("$.wavelength_points: at most 32 control points");
      for (size_t i = 0; i < pts.size(); ++i) {
        const auto& q = pts[i];
        const std::string path = "$.wavelength_points[" + std::to_string(i) + "]";
        if (!q.is_array() || q.size() != 3 || !q[0].is_number() || !q[1].is_number() || !q[2].is_number())
          throw ParamError(path + ": must be [x, y, lambda]");
        const double l = q[2].get<double>();
        if (!(l > 0) || !std::isfinite(l)) throw ParamError(path + ": lambda must be a positive length");
        ip.wavelength_points.push_back({q[0].get<double>(), q[1].get<double>(), l});
      }
      ip.wavelength = 1.0;  // unused: the field gives lambda per pixel
    }
    if (!multi_wavelength && p.has("wavelength")) {
      const auto& w = p.raw("wavelength");
      if (w.is_string() && w.get<std::string>() == "auto") {
        ip.wavelength.reset();
      } else if (w.is_number()) {
        const double l = w.get<double>();
        if (!(l > 0) || !std::isfinite(l)) throw ParamError("$.wavelength: must be a positive length or \"auto\"");
        ip.wavelength = l;
      } else {
        throw ParamError("$.wavelength: must be a positive length or \"auto\"");
      }
    }
    if (p.has("phase_rad") && p.has("bias_retardation"))
      throw ParamError("$.bias_retardation: give the bias retardation or phase_rad, not both (the bias sets phi per "
                       "pixel's wavelength)");
    if (p.has("phase_rad") && p.raw("phase_rad").is_string()) {
      if (p.raw("phase_rad").get<std::string>() != "auto") throw ParamError("$.phase_rad: must be a number or \"auto\"");
      ip.auto_phase = true;
    } else {
      ip.phase_rad = p.number("phase_rad", ip.phase_rad);
      if (!std::isfinite(ip.phase_rad)) throw ParamError("$.phase_rad: must be finite");
    }
    if (p.has("bias_retardation")) {
      const double b = p.number("bias_retardation", 0.0);
      if (!std::isfinite(b)) throw ParamError("$.bias_retardation: must be a finite length");
      ip.bias_retardation = b;
    }
    ip.amplitude_ratio = p.number("amplitude_ratio", ip.amplitude_ratio);
    if (!(ip.amplitude_ratio >= 0 && ip.amplitude_ratio <= 1)) throw ParamError("$.amplitude_ratio: must lie in [0, 1]");
    ip.spectrum = p.string("spectrum", ip.spectrum);
    if (ip.spectrum != "monochromatic" && ip.spectrum != "D65" && ip.spectrum != "A")
      throw ParamError("$.spectrum: must be \"monochromatic\", \"D65\" or \"A\"");
    if (p.has("crossed_polars")) {
      const auto& c = p.raw("crossed_polars");
      if (!c.is_boolean()) throw ParamError("$.crossed_polars: must be true or false");
      ip.crossed_polars = c.get<bool>();
    }
    if (ip.white()) {
      if (multi_wavelength) throw ParamError("$.spectrum: white light is a single-wavelength mode's; this one takes wavelength_points");
      if (p.has("wavelength")) throw ParamError("$.wavelength: white light sums 380-780 nm; give nm_per_unit instead");
      ip.nm_per_unit = p.number("nm_per_unit", 0.0);
      if (!(ip.nm_per_unit > 0) || !std::isfinite(ip.nm_per_unit))
        throw ParamError("$.nm_per_unit: white light needs the length unit in nm (a positive number)");
      ip.wavelength = 1.0;  // unused: each sample's lambda
      if (ip.auto_phase)
        throw ParamError("$.phase_rad: the automatic phase needs one wavelength a pixel; white light sums 380-780 nm");
    } else if (ip.crossed_polars) {
      throw ParamError("$.crossed_polars: crossed polars are a white-light form (spectrum \"D65\" or \"A\")");
    }
    ip.modulation = p.number("modulation", ip.modulation);
    if (!(ip.modulation >= 0 && ip.modulation <= 1)) throw ParamError("$.modulation: must lie in [0, 1]");
    if (p.has("fringe_filter")) {
      const auto& f = p.raw("fringe_filter");
      if (!f.is_boolean()) throw ParamError("$.fringe_filter: must be true or false");
      ip.fringe_filter = f.get<bool>();
    }
    ip.fringe_footprint_px = p.number("fringe_footprint_px", ip.fringe_footprint_px);
    if (!(ip.fringe_footprint_px > 0 && ip.fringe_footprint_px <= 16))
      throw ParamError("$.fringe_footprint_px: must lie in (0, 16] pixels");
    return ip;
  }

  // The parameters above as mode_abi.h's params_schema entries (a JSON array's items, no brackets).
  // The ranges keep the interference pass's float arithmetic finite (float's largest is 3.4e38) for
  // an OPD up to 1e15 length units (1e5 voxels of 1e9 units at |f| <= 10, the index map's bound):
  // lambda in [1e-20, 1e20] length units puts u = d / lambda below 1e35, with room for the fringe
  // filter's differences times its 16-pixel footprint; |bias| <= 1e15 length units keeps
  // 2 pi bias / lambda (and bias times nm_per_unit, in [1e-20, 1e20] nm) below 1e36; |phi| <= 1e6 rad
  // keeps phi / 2 pi's fraction to about 0.1 rad in float. Beyond them (wavelength 1e39 is infinite
  // in float, 1e-45 a denormal whose inverse is) three quarters of the pixels were NaN, silently.
  static std::string schema_items(bool multi_wavelength) {
    std::string s;
    if (multi_wavelength)
      s += R"ifo({"name": "wavelength_points", "label": "wavelength points", "type": "screen_points", "unit": "length", "min_points": 1, "max_points": 32,
               "positive": true, "range": [1e-20, 1e20], "default": [[0.5, 0.5, 1.0]],
               "doc": "control points [x, y, lambda]: x, y normalised image coordinates, lambda a length; lambda(x) is interpolated over the screen"},)ifo";
    else
      s += R"ifo({"name": "wavelength", "label": "wavelength", "type": "length_or_auto", "unit": "length", "positive": true, "range": [1e-20, 1e20], "default": "auto",
               "ui": {"min": 0.01, "max": 20, "log": true},
               "doc": "wavelength lambda in the volume's length unit, or auto: the OPD range (1st to 99th percentile) spans lambda/4"},)ifo";
    s += R"ifo({"name": "phase_rad", "label": "phase", "type": "number_or_auto", "unit": "rad", "range": [-1e6, 1e6], "default": 1.5707963267948966, "ui": {"min": 0, "max": 6.2831853},
             "doc": "phase-plate offset phi; pi/2 (a quarter-wave plate) makes the response to a small OPD linear; auto puts the specimen's OPD midpoint there"},
            {"name": "bias_retardation", "label": "bias retardation", "type": "number", "unit": "length", "range": [-1e15, 1e15], "optional": true, "ui": {"min": 0, "max": 1},
             "doc": "DIC bias retardation (de Senarmont): phi = 2 pi bias / lambda at each pixel's lambda; instead of phase_rad"},
            {"name": "amplitude_ratio", "label": "amplitude ratio", "type": "number", "unit": "", "range": [0, 1], "default": 1,
             "doc": "t, the two beams' amplitude ratio (a phase ring's transmittance): I = 2 (1 + t^2 + 2 t cos delta) / (1 + t)^2"},
            {"name": "spectrum", "label": "spectrum", "type": "choice", "choices": ["monochromatic", "D65", "A"], "default": "monochromatic",
             "doc": "monochromatic at lambda, or white light under CIE illuminant D65 or A (380-780 nm, the CIE 1931 observer)"},
            {"name": "nm_per_unit", "label": "nanometres per length unit", "type": "number", "unit": "nm", "range": [1e-20, 1e20], "optional": true, "positive": true, "ui": {"min": 0, "max": 1},
             "doc": "white light: the volume's length unit in nm, so the OPD is a real retardation"},
            {"name": "crossed_polars", "label": "crossed polars", "type": "bool", "default": false,
             "doc": "white light between crossed polars: sin^2(pi retardation / lambda), the Michel-Levy colours"},
            {"name": "modulation", "label": "modulation", "type": "number", "unit": "", "range": [0, 1], "default": 0.5,
             "doc": "mu: the interference image's weight against the DVR image (1: no DVR)"},
            {"name": "fringe_filter", "label": "fringe filter", "type": "bool", "default": true,
             "doc": "fringes finer than a pixel fade to their mean instead of aliasing"},
            {"name": "fringe_footprint_px", "label": "fringe footprint", "type": "number", "unit": "px", "range": [0, 16], "positive": true, "default": 1,
             "ui": {"min": 0.5, "max": 4}, "doc": "the fringe filter's averaging box (1: the detector pixel; 2: band-limited at Nyquist)"})ifo";
    return s;
  }

  nlohmann::json describe() const {
    nlohmann::json j;
    if (multi_wavelength) {
      j["wavelength_points"] = wavelength_points;
    } else if (wavelength)
      j["wavelength"] = *wavelength;
    else
      j["wavelength"] = "auto";
    if (bias_retardation) j["bias_retardation"] = *bias_retardation;
    else if (auto_phase) j["phase_rad"] = "auto";
    else j["phase_rad"] = phase_rad;
    j["amplitude_ratio"] = amplitude_ratio;
    j["spectrum"] = spectrum;
    if (white()) {
      j.erase("wavelength");
      j["nm_per_unit"] = nm_per_unit;
      j["crossed_polars"] = crossed_polars;
    }
    j["modulation"] = modulation;
    j["fringe_filter"] = fringe_filter;
    j["fringe_footprint_px"] = fringe_footprint_px;
    return j;
  }
};

// The mode's region in pixels, [x0, x1) x [y0, y1), rounded as the host rounds it (one rounding:
// plugin/region_pixels.hpp).
inline std::array<int, 4> region_pixels(const IfoFrameInfo& f) {
  return region_pixels(f.region, int(f.width), int(f.height));
}

// Declares [wavelength_field], [autorange] and interfere. `dvr` is IFO_RESOURCE_NONE when mu = 1 (no DVR input). The
// handles are this frame's; the sources must outlive the plan call: keep this object in the mode.
struct InterferencePasses {
  IfoResource color = IFO_RESOURCE_NONE, lambda = IFO_RESOURCE_NONE, field = IFO_RESOURCE_NONE,
              phase_mid = IFO_RESOURCE_NONE, phase = IFO_RESOURCE_NONE;
  std::string source_interfere, source_lambda, source_field, source_phase;

  void add(Planner& planner, const IfoFrameInfo& frame, IfoResource value, IfoResource dvr, const InterferenceParams& ip) {
    const auto rect = region_pixels(frame);
    lambda = field = phase_mid = phase = IFO_RESOURCE_NONE;
    if (ip.multi_wavelength) {
      // The wavelength image: once per frame, cached while the points and the size stay.
      source_field = "#version 450\n#extension GL_GOOGLE_include_directive : require\n#include \"wavelength_field.glsl\"\n";
      struct {
        int32_t count[4];
        float points[32][4];
      } params{};
      params.count[0] = int32_t(ip.wavelength_points.size());
      for (size_t i = 0; i < ip.wavelength_points.size(); ++i) {
        params.points[i][0] = float(ip.wavelength_points[i][0] * frame.width);
        params.points[i][1] = float(ip.wavelength_points[i][1] * frame.height);
        params.points[i][2] = float(ip.wavelength_points[i][2]);
      }
      field = planner.add_pass(Pass("wavelength_field", source_field.c_str(), "wavelength_field.glsl")
                                   .output("wavelength", IFO_FORMAT_R32F)
                                   .params(params))[0];
    }
    // The percentile passes' parameters: P1 and P99 over the mode's region (a lens's circle, not its
    // rectangle), every second pixel each way.
    struct {
      int32_t region[4];
      float cfg[4];
      float circle[4];
    } range_params = {{rect[0], rect[1], rect[2], rect[3]}, {0.01f, 0.99f, 4.0f, 2.0f}, {0, 0, 0, 0}};
    if (frame.region.kind == IFO_REGION_CIRCLE) {
      range_params.circle[0] = 0.5f * (frame.region.x0 + frame.region.x1) * float(frame.width);
      range_params.circle[1] = 0.5f * (frame.region.y0 + frame.region.y1) * float(frame.height);
      range_params.circle[2] = 0.5f * (frame.region.y1 - frame.region.y0) * float(frame.height);
      range_params.circle[3] = 1.0f;
    }
    // One pass for both statistics (robust_range.glsl): they read the same OPD.
    const bool want_lambda = !ip.wavelength && !ip.white();
    if (want_lambda || ip.auto_phase) {
      source_lambda = "#version 450\n#extension GL_GOOGLE_include_directive : require\n";
      if (want_lambda) source_lambda += "#define WANT_LAMBDA 1\n";
      if (ip.auto_phase) source_lambda += "#define WANT_MIDPOINT 1\n";
      source_lambda += "#include \"robust_range.glsl\"\n";
      Pass range("autorange", source_lambda.c_str(), "robust_range.glsl");
      range.input(value);
      if (want_lambda) range.output("lambda", IFO_FORMAT_R32F);
      if (ip.auto_phase) range.output("phase_mid", IFO_FORMAT_R32F);
      const auto outs = planner.add_pass(range.params(range_params).size(1, 1));
      if (want_lambda) lambda = outs[0];
      if (ip.auto_phase) phase_mid = outs[want_lambda ? 1 : 0];
    }
    if (ip.auto_phase) {
      // The phase in use as one value (the scalar `phase_rad`), at the one wavelength of the image,
      // or at a multi-wavelength mode's reference wavelength: the geometric mean of its points'.
      // (Once each pixel took its own phi at its own lambda: the medium's intensity, 2 mu cos^2(phi/2)
      // at an OPD of 0, then changed with lambda, a dark halo around a control point in empty
      // background.)
      source_phase = "#version 450\n#extension GL_GOOGLE_include_directive : require\n";
      source_phase += want_lambda ? "#define AUTO_LAMBDA 1\n#define B_OUT 2\n" : "#define B_OUT 1\n";
      source_phase += "#include \"auto_phase.glsl\"\n";
      Pass phase_pass("auto_phase", source_phase.c_str(), "auto_phase.glsl");
      phase_pass.input(phase_mid);
      if (want_lambda) phase_pass.input(lambda);
      double given = ip.wavelength.value_or(0.0);
      if (ip.multi_wavelength && !ip.wavelength_points.empty()) {
        double log_sum = 0;
        for (const auto& q : ip.wavelength_points) log_sum += std::log(q[2]);
        given = std::exp(log_sum / double(ip.wavelength_points.size()));
      }
      struct {
        float lambda[4];
      } phase_params = {{float(given), float(given - double(float(given))), 0.0f, 0.0f}};
      phase = planner.add_pass(phase_pass.output("phase", IFO_FORMAT_R32F).params(phase_params).size(1, 1))[0];
    }
    std::vector<IfoResource> inputs = {value};
    std::string defines;
    if (dvr != IFO_RESOURCE_NONE) {
      defines += "#define HAS_DVR 1\n#define B_DVR " + std::to_string(inputs.size()) + "\n";
      inputs.push_back(dvr);
    }
    if (ip.white()) {
      defines += "#define WHITE_LIGHT 1\n";
    } else if (!ip.wavelength) {
      defines += "#define AUTO_LAMBDA 1\n#define B_LAMBDA " + std::to_string(inputs.size()) + "\n";
      inputs.push_back(lambda);
    } else if (ip.multi_wavelength) {
      defines += "#define LAMBDA_IMAGE 1\n#define B_LAMBDA " + std::to_string(inputs.size()) + "\n";
      inputs.push_back(field);
    }
    if (ip.auto_phase && ip.multi_wavelength) {
      defines += "#define PHASE_IMAGE 1\n#define B_PHASE " + std::to_string(inputs.size()) + "\n";
      inputs.push_back(phase);
    } else if (ip.auto_phase) {
      defines += "#define AUTO_PHASE 1\n#define B_PHASE " + std::to_string(inputs.size()) + "\n";
      inputs.push_back(phase_mid);
    }
    defines += "#define B_OUT " + std::to_string(inputs.size()) + "\n";
    source_interfere = "#version 450\n#extension GL_GOOGLE_include_directive : require\n" + defines +
                       "#include \"interfere_pass.glsl\"\n";
    struct {
      float optics[4];
      int32_t region[4];
      float beams[4];
      float white_cfg[4];
      float white[optics::kWhiteSamples][4];
    } params = {{float(ip.wavelength.value_or(0.0)), float(ip.phase_rad), float(ip.modulation), ip.fringe_filter ? float(ip.fringe_footprint_px) : 0.0f},
                {rect[0], rect[1], rect[2], rect[3]},
                {float(ip.amplitude_ratio), float(ip.bias_retardation.value_or(0.0)), ip.bias_retardation ? 1.0f : 0.0f,
                 // (the wavelength's remainder: a given lambda keeps its double digits)
                 float(ip.wavelength.value_or(0.0) - double(float(ip.wavelength.value_or(0.0))))},
                {float(ip.nm_per_unit), ip.crossed_polars ? 1.0f : 0.0f, 0.0f, 0.0f},
                {}};
    if (ip.white()) {
      const auto w = optics::white_weights(ip.spectrum == "A" ? optics::Illuminant::A : optics::Illuminant::D65);
      for (int i = 0; i < optics::kWhiteSamples; ++i)
        for (int k = 0; k < 4; ++k) params.white[i][k] = float(k < 3 ? w[size_t(i)].rgb[size_t(k)] : w[size_t(i)].nm);
    }
    Pass pass("interfere", source_interfere.c_str(), "interfere_pass.glsl");
    for (const auto& in : inputs) pass.input(in);
    color = planner.add_pass(pass.output("color", IFO_FORMAT_RGBA32F).params(params))[0];
  }

  // The interference image as the mode's output: display range [0, 1 + mu]; the value (OPD or dOPD) as
  // the EXR channel `value_name` in `unit`, the wavelength field as `wavelength` in the
  // multi-wavelength variants, the automatic wavelength as the scalar `wavelength`, the automatic
  // phase's OPD midpoint (length units) as the scalar `phase_centre_opd`, and, with one wavelength
  // for the image, the automatic phase itself (rad) as the scalar `phase_rad`.
  void set_output(Planner& planner, const InterferenceParams& ip, IfoResource value, const char* value_name,
                  const std::string& unit) const {
    // The image's range: mu I + (1 - mu) I_dvr with I in [0, 2] reaches 1 + mu, so mu -> 0 shows
    // the DVR image as DVR does and a lens at mu = 0.5 is not dimmed against its context by a fixed
    // [0, 2]; between crossed polars I = sin^2 stays in [0, 1].
    Output out(color, 0.0f, ip.crossed_polars ? 1.0f : float(1.0 + ip.modulation));
    out.extra(value, value_name, unit);
    if (ip.multi_wavelength) out.extra(field, "wavelength", unit);
    if (!ip.wavelength && !ip.white()) out.scalar(lambda, "wavelength");
    if (ip.auto_phase) out.scalar(phase_mid, "phase_centre_opd");
    if (phase != IFO_RESOURCE_NONE) out.scalar(phase, "phase_rad");
    planner.set_output(out);
  }
};

}  // namespace interfero::mode
