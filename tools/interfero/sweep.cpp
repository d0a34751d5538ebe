// `interfero bench --sweep step`: error against run time. Each mode is rendered at steps 2, 1, 0.5
// and 0.25 voxel; its time per frame is measured as `bench` measures it, and its OPD/dOPD and final
// image are compared with the exact references of engine/optics (the exact line integral of the
// trilinear field; DVR's discrete model at a step of 1/8 voxel, converged for display). Writes
// DIR/sweep.csv and DIR/sweep.svg and prints the observed convergence order.
#include "commands.hpp"

#include <interfero/core/atomic_file.hpp>
#include <interfero/app/assets.hpp>

#include <interfero/optics/interference.hpp>
#include <interfero/reference/reference_dvr.hpp>
#include <interfero/reference/reference_opd.hpp>

#include <spdlog/spdlog.h>

#include <cmath>
#include <fstream>
#include <numbers>

namespace interfero::tool {

namespace {

// The sweep's reference kind for a mode ("emission-absorption", "opd", "sheared-opd"; "" for none) and the name of the
// field it compares ("OPD", "dOPD"; "" for the image only).
const nlohmann::json* sweep_entry(const std::string& mode) {
  for (const auto& e : bench_choices()["sweep"])
    if (e["mode"] == mode) return &e;
  return nullptr;
}
std::string sweep_reference(const std::string& mode) {
  const auto* e = sweep_entry(mode);
  return e ? (*e)["reference"].get<std::string>() : "";
}
std::string sweep_field(const std::string& mode) {
  const auto* e = sweep_entry(mode);
  return e ? (*e)["field"].get<std::string>() : "";
}

}  // namespace

namespace {

struct Row {
  std::string mode;
  double step = 0, median_ms = 0;
  double field_rms = 0, field_max = 0, field_rel_rms = 0;  // OPD or dOPD, length units
  double image_rms = 0, image_max = 0;                      // final RGB, linear units
};

struct Err {
  double rms = 0, max = 0, ref_rms = 0;
};

// A field channel's values, both words of a compensated one.
std::vector<double> two_words(const render::ExtraChannel& e) {
  std::vector<double> v(e.values.size());
  for (size_t i = 0; i < v.size(); ++i) v[i] = e.value(i);
  return v;
}

template <class T>
Err compare(const std::vector<T>& got, const std::vector<double>& ref, size_t stride = 1, size_t channels = 1) {
  Err e;
  double s2 = 0, r2 = 0;
  size_t n = 0;
  for (size_t i = 0; i < ref.size(); i += stride)
    for (size_t c = 0; c < channels; ++c) {
      const double d = std::abs(double(got[i + c]) - ref[i + c]);
      e.max = std::max(e.max, d);
      s2 += d * d;
      r2 += ref[i + c] * ref[i + c];
      ++n;
    }
  e.rms = std::sqrt(s2 / double(std::max<size_t>(n, 1)));
  e.ref_rms = std::sqrt(r2 / double(std::max<size_t>(n, 1)));
  return e;
}

// Least-squares slope of log(err) against log(step): the observed order of convergence.
double order(const std::vector<Row>& rows, const std::string& mode, bool image) {
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  int n = 0;
  for (const auto& r : rows) {
    const double e = image ? r.image_rms : r.field_rms;
    if (r.mode != mode || !(e > 0)) continue;
    const double x = std::log(r.step), y = std::log(e);
    sx += x, sy += y, sxx += x * x, sxy += x * y;
    ++n;
  }
  return n >= 2 ? (n * sxy - sx * sy) / (n * sxx - sx * sx) : 0.0;
}

std::string svg_plot(const std::vector<Row>& rows, const std::vector<std::string>& modes, const std::string& title) {
  // Log-log: x = ms per frame, y = relative RMS error of the field (solid) and RMS error of the image (dashed).
  const double W = 760, H = 480, L = 80, R = 200, T = 50, B = 60;
  double xmin = 1e300, xmax = -1e300, ymin = 1e300, ymax = -1e300;
  for (const auto& r : rows) {
    xmin = std::min(xmin, r.median_ms), xmax = std::max(xmax, r.median_ms);
    for (double e : {r.field_rel_rms, r.image_rms})
      if (e > 0) ymin = std::min(ymin, e), ymax = std::max(ymax, e);
  }
  const double lx0 = std::floor(std::log10(xmin * 0.8)), lx1 = std::ceil(std::log10(xmax * 1.25));
  const double ly0 = std::floor(std::log10(ymin)), ly1 = std::ceil(std::log10(ymax));
  auto X = [&](double v) { return L + (std::log10(v) - lx0) / (lx1 - lx0) * (W - L - R); };
  auto Y = [&](double v) { return H - B - (std::log10(v) - ly0) / std::max(ly1 - ly0, 1.0) * (H - T - B); };
  std::string s = fmt::format(
      "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{}\" height=\"{}\" font-family=\"sans-serif\" font-size=\"12\">\n"
      "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n<text x=\"{}\" y=\"24\" font-size=\"15\">{}</text>\n",
      W, H, L, title);
  for (double e = lx0; e <= lx1; e += 1) {
    for (int m = 1; m < 10; ++m) {
      const double v = m * std::pow(10.0, e);
      if (std::log10(v) > lx1) break;
      s += fmt::format("<line x1=\"{0:.1f}\" y1=\"{1}\" x2=\"{0:.1f}\" y2=\"{2}\" stroke=\"#{3}\"/>\n", X(v), T, H - B,
                       m == 1 ? "bbb" : "eee");
      if (m == 1 || m == 2 || m == 5)
        s += fmt::format("<text x=\"{:.1f}\" y=\"{}\" text-anchor=\"middle\">{:g}</text>\n", X(v), H - B + 16, v);
    }
  }
  for (double e = ly0; e <= ly1; e += 1) {
    s += fmt::format("<line x1=\"{}\" y1=\"{:.1f}\" x2=\"{}\" y2=\"{:.1f}\" stroke=\"#bbb\"/>\n", L, Y(std::pow(10.0, e)),
                     W - R, Y(std::pow(10.0, e)));
    s += fmt::format("<text x=\"{}\" y=\"{:.1f}\" text-anchor=\"end\">1e{:g}</text>\n", L - 6, Y(std::pow(10.0, e)) + 4, e);
  }
  s += fmt::format("<text x=\"{}\" y=\"{}\" text-anchor=\"middle\">time per frame (ms, log)</text>\n", (L + W - R) / 2,
                   H - 18);
  s += fmt::format("<text transform=\"translate(18,{}) rotate(-90)\" text-anchor=\"middle\">error (log)</text>\n",
                   (T + H - B) / 2);
  const char* colours[] = {"#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e"};
  int ci = 0, legend_y = int(T) + 10;
  for (const auto& mode : modes) {
    const char* col = colours[ci++ % 5];
    for (int kind = 0; kind < 2; ++kind) {
      std::string pts;
      for (const auto& r : rows) {
        const double e = kind == 0 ? r.field_rel_rms : r.image_rms;
        if (r.mode != mode || !(e > 0)) continue;
        pts += fmt::format("{:.1f},{:.1f} ", X(r.median_ms), Y(e));
        s += fmt::format("<circle cx=\"{:.1f}\" cy=\"{:.1f}\" r=\"3.5\" fill=\"{}\"/>\n", X(r.median_ms), Y(e), col);
        if (kind == 0)
          s += fmt::format("<text x=\"{:.1f}\" y=\"{:.1f}\" font-size=\"10\" fill=\"{}\">{:g}</text>\n", X(r.median_ms) + 5,
                           Y(e) - 5, col, r.step);
      }
      if (pts.empty()) continue;
      s += fmt::format("<polyline points=\"{}\" fill=\"none\" stroke=\"{}\" stroke-width=\"2\"{}/>\n", pts, col,
                       kind == 1 ? " stroke-dasharray=\"6,4\"" : "");
      s += fmt::format("<line x1=\"{}\" y1=\"{}\" x2=\"{}\" y2=\"{}\" stroke=\"{}\" stroke-width=\"2\"{}/>\n", W - R + 12,
                       legend_y, W - R + 40, legend_y, col, kind == 1 ? " stroke-dasharray=\"6,4\"" : "");
      s += fmt::format("<text x=\"{}\" y=\"{}\">{} {}</text>\n", W - R + 46, legend_y + 4, mode,
                       kind == 0 && !sweep_field(mode).empty() ? sweep_field(mode) + " (rel. RMS)" : std::string("image (RMS)"));
      legend_y += 20;
    }
  }
  s += fmt::format("<text x=\"{}\" y=\"{}\" font-size=\"10\" fill=\"#555\">labels: step in voxels</text>\n", W - R + 12,
                   legend_y + 10);
  s += "</svg>\n";
  return s;
}

}  // namespace

Status cmd_sweep(const GlobalOptions& g, const RenderOptions& ro, const BenchOptions& b, const std::string& out_dir) {
  IFO_TRY(s, open_session(g, ro));
  const std::vector<double> steps = {2.0, 1.0, 0.5, 0.25};
  const auto modes = s.scene.modes;
  std::vector<Row> rows;
  std::vector<std::string> names;
  // DVR's converged image: the discrete model at 1/8 voxel.
  optics::ReferenceSettings rs;
  rs.width = s.frame.width;
  rs.height = s.frame.height;
  rs.camera = s.frame.camera;
  rs.step_voxels = 0.125;
  rs.background = s.frame.background;
  spdlog::info("sweep: computing the exact references ({}x{}, {} modes)", s.frame.width, s.frame.height, modes.size());
  const auto dvr_ref = optics::reference_dvr(*s.volume, s.stats, s.scene.transfer_function, rs);
  optics::ExactOpd exact(*s.volume, s.stats, s.index_map);
  std::vector<double> opd_ref;
  for (const auto& m : modes) {
    // Which exact reference a mode is compared with: data (assets/bench/bench.json), not names here.
    const std::string ref = sweep_reference(m.name);
    const bool pc = ref == "opd", dic = ref == "sheared-opd";
    if (!pc && !dic && ref != "emission-absorption") {
      spdlog::warn("sweep: no exact reference for mode {}; skipped", m.name);
      continue;
    }
    names.push_back(m.name);
    nlohmann::json params = m.params;
    std::vector<double> field_ref, image_ref;
    if (pc || dic) {
      if (dic) {
        const double amount = params.value("shear_voxels", 1.0) * s.volume->min_spacing();
        const double a = params.value("shear_angle_deg", 45.0) * std::numbers::pi / 180.0;
        field_ref = exact.sheared_difference(s.frame.camera, s.frame.width, s.frame.height, amount * std::cos(a),
                                             -amount * std::sin(a));
      } else {
        if (opd_ref.empty()) opd_ref = exact.image(s.frame.camera, s.frame.width, s.frame.height);
        field_ref = opd_ref;
      }
      // One wavelength for every step: the automatic rule applied to the exact field.
      if (!params.contains("wavelength") || params["wavelength"] == "auto")
        params["wavelength"] = optics::auto_wavelength(field_ref, s.frame.width, s.frame.height);
      optics::InterferenceSettings is;
      is.wavelength = params["wavelength"].get<double>();
      if (params.contains("phase_rad") && params["phase_rad"] == "auto")
        is.phase_rad = std::numbers::pi / 2 - 2 * std::numbers::pi *
                                                  optics::auto_phase_midpoint(field_ref, s.frame.width, s.frame.height) /
                                                  is.wavelength;
      else
        is.phase_rad = params.value("phase_rad", std::numbers::pi / 2);
      is.modulation = params.value("modulation", 0.5);
      is.fringe_filter = params.value("fringe_filter", true);
      is.fringe_footprint_px = params.value("fringe_footprint_px", 1.0);
      image_ref = optics::reference_interference(field_ref, is.modulation < 1 ? dvr_ref : std::vector<double>{},
                                                 s.frame.width, s.frame.height, is);
    } else {
      image_ref = dvr_ref;
    }
    // The midpoint rule at each step; for a mode whose field is a piecewise-linear channel (the OPD,
    // the dOPD), the exact integrator too, at steps where the midpoint rule is far off.
    std::vector<std::pair<double, render::Integrator>> runs;
    for (double step : steps) runs.push_back({step, render::Integrator::Midpoint});
    if (pc || dic) {
      names.push_back(m.name + "+exact");
      for (double step : {4.0, 2.0, 1.0}) runs.push_back({step, render::Integrator::Exact});
    }
    for (const auto& [step, integrator] : runs) {
      s.renderer->clear_modes();
      IFO_TRY(loaded, s.registry->load(m.name));
      IFO_TRY_STATUS(s.renderer->add_mode(*loaded, params.dump()));
      s.frame.step_voxels = step;
      s.frame.integrator = integrator;
      s.set_azimuth_offset(0);
      IFO_TRY(images, s.renderer->render(s.frame));
      const auto& img = images.front();
      Row row;
      row.mode = integrator == render::Integrator::Exact ? m.name + "+exact" : m.name;
      row.step = step;
      const Err ie = compare(img.rgba, image_ref, 4, 3);
      row.image_rms = ie.rms;
      row.image_max = ie.max;
      if (!field_ref.empty()) {
        const Err fe = compare(two_words(img.extra.front()), field_ref);
        row.field_rms = fe.rms;
        row.field_max = fe.max;
        row.field_rel_rms = fe.ref_rms > 0 ? fe.rms / fe.ref_rms : 0;
      }
      // Time it as bench does (the camera turns a degree a frame).
      s.renderer->clear_modes();
      IFO_TRY_STATUS(s.renderer->add_mode(*loaded, params.dump()));
      auto timed = run_bench_current(s, b, m.name);
      if (!timed) return timed.error();
      row.median_ms = timed->median_ms;
      rows.push_back(row);
      spdlog::info("sweep: {} step {}: {:.1f} ms", row.mode, step, row.median_ms);
    }
  }
  s.frame.step_voxels = s.scene.step_voxels;
  s.frame.integrator = render::Integrator::Midpoint;

  std::error_code ec;
  std::filesystem::create_directories(out_dir, ec);
  std::string csv = "mode,step_voxels,median_ms,field_rms,field_max,field_rel_rms,image_rms,image_max\n";
  std::printf("%-7s %6s %10s %12s %12s %12s %12s %12s\n", "mode", "step", "ms/frame", "field RMS", "field max",
              "field relRMS", "image RMS", "image max");
  for (const auto& r : rows) {
    csv += fmt::format("{},{},{:.4f},{:.6e},{:.6e},{:.6e},{:.6e},{:.6e}\n", r.mode, r.step, r.median_ms, r.field_rms,
                       r.field_max, r.field_rel_rms, r.image_rms, r.image_max);
    std::printf("%-7s %6g %10.2f %12.3e %12.3e %12.3e %12.3e %12.3e\n", r.mode.c_str(), r.step, r.median_ms, r.field_rms,
                r.field_max, r.field_rel_rms, r.image_rms, r.image_max);
  }
  for (const auto& m : names) {
    if (m.size() > 6 && m.compare(m.size() - 6, 6, "+exact") == 0) continue;  // (no order: exact at every step)
    if (!sweep_field(m).empty())
      std::printf("observed convergence order, %s %s: %.2f (least squares over steps 2..0.25)\n", m.c_str(),
                  sweep_field(m).c_str(), order(rows, m, false));
    std::printf("observed convergence order, %s image: %.2f\n", m.c_str(), order(rows, m, true));
  }
  IFO_TRY_STATUS(write_file_atomically(std::filesystem::path(out_dir) / "sweep.csv", csv));
  IFO_TRY_STATUS(write_file_atomically(
      std::filesystem::path(out_dir) / "sweep.svg",
      svg_plot(rows, names,
               fmt::format("Error against run time: {}, {}x{}, step 2 to 1/4 voxel", s.volume_label, s.frame.width,
                           s.frame.height))));
  spdlog::info("sweep: wrote {}/sweep.csv and {}/sweep.svg", out_dir, out_dir);
  return check_validation(s);
}

}  // namespace interfero::tool
