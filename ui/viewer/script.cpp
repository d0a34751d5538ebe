#include "script.hpp"

#include <interfero/core/atomic_file.hpp>
#include <interfero/core/parse_number.hpp>
#include <interfero/gpu/resources.hpp>
#include <interfero/scene/camera.hpp>

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>
#include <thread>

#include <unistd.h>

namespace interfero::ui {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;
using Edit = ViewerModel::Edit;

namespace {

// The process's resident set (/proc/self/statm), KiB; 0 where it cannot be read.
uint64_t resident_kib() {
  std::ifstream f("/proc/self/statm");
  uint64_t size = 0, resident = 0;
  if (!(f >> size >> resident)) return 0;
  return resident * uint64_t(sysconf(_SC_PAGESIZE)) / 1024;
}

double median(std::vector<double> ms) {
  std::sort(ms.begin(), ms.end());
  return ms[ms.size() / 2];
}

}  // namespace

Status Script::load(const std::string& file) {
  file_ = file;
  std::ifstream f(file);
  if (!f) return input_error(fmt::format("{}: the script cannot be read", file));
  std::string line;
  while (std::getline(f, line)) {
    const auto h = line.find('#');
    if (h != std::string::npos) line.resize(h);
    if (line.find_first_not_of(" \t\r") != std::string::npos) lines_.push_back(line);
  }
  return Ok{};
}

Status Script::step() {
  if (edits_at_start_ < 0) edits_at_start_ = m_.edits();
  if (!wait_file_.empty()) {
    std::error_code ec;
    if (std::filesystem::exists(wait_file_, ec) || Clock::now() - waiting_since_ > std::chrono::seconds(60)) {
      if (!std::filesystem::exists(wait_file_, ec)) spdlog::warn("wait-file: gave up after 60 s ({})", wait_file_);
      wait_file_.clear();
    }
    return Ok{};
  }
  if (wait_edits_ >= 0) {
    if (m_.edits() >= wait_edits_ || Clock::now() - waiting_since_ > std::chrono::seconds(30)) {
      if (m_.edits() < wait_edits_) spdlog::warn("wait-edits: gave up after 30 s ({} edits)", m_.edits());
      wait_edits_ = -1;
    }
    return Ok{};
  }
  if (waiting_input_) {
    const bool done = wait_inputs_ > 0 ? input_.inputs() >= wait_inputs_ : input_.drags() > 0;
    if (done || Clock::now() - waiting_since_ > std::chrono::seconds(30)) {
      if (!done) spdlog::warn("wait-input: gave up after 30 s ({} drags, {} inputs)", input_.drags(), input_.inputs());
      waiting_input_ = false;
    }
    return Ok{};
  }
  if (wait_frames_ > 0) {
    --wait_frames_;
    return Ok{};
  }
  if (pos_ < lines_.size()) return run(lines_[pos_++]);
  return Ok{};
}

Status Script::measure_drag(int n) {
  // N frames of a drag (2 degrees each), each rendered and presented as the loop would.
  std::vector<double> ms;
  for (int i = 0; i < n; ++i) {
    m_.set_interacting(true);
    IFO_TRY_STATUS(m_.edit(
        [](app::Scene& sc) {
          sc.camera.view.clear();
          sc.camera.azimuth_deg += 2.0;
        },
        Edit::View));
    IFO_TRY(t, host_.frame());
    ms.push_back(t);
    m_.adapt_drag_size(t);
  }
  const double med = median(ms);
  spdlog::info("measure-drag: {} frames at {}x{} ({}, {} lenses), median {:.1f} ms a frame = {:.1f} frames/s", n,
               m_.frame_width(), m_.frame_height(), m_.context(), m_.scene().lenses.size(), med, 1000.0 / med);
  m_.set_interacting(false);
  return Ok{};
}

Status Script::measure_frame(int n) {
  // N full-size frames, each after a camera turn of 0.5 degree (the frame a drag refines to when
  // it stops): rays cast anew, composed and presented.
  std::vector<double> ms;
  m_.set_interacting(false);
  for (int i = 0; i < n; ++i) {
    IFO_TRY_STATUS(m_.edit(
        [](app::Scene& sc) {
          sc.camera.view.clear();
          sc.camera.azimuth_deg += 0.5;
        },
        Edit::View));
    IFO_TRY(t, host_.frame());
    ms.push_back(t);
  }
  spdlog::info("measure-frame: {} frames at {}x{} ({}, {} lenses), median {:.1f} ms a frame", n, m_.frame_width(),
               m_.frame_height(), m_.context(), m_.scene().lenses.size(), median(ms));
  return Ok{};
}

Status Script::measure_lambda() {
  // From a λ change to the frame on screen (the rays are not cast again).
  if (!m_.context_params()) return input_error(fmt::format("{}: measure-lambda needs a context mode", file_));
  if (m_.dirty() || m_.low_res_shown()) {
    m_.set_interacting(false);
    IFO_TRY(t, host_.frame());
    (void)t;
  }
  std::vector<double> ms;
  for (int i = 0; i < 5; ++i) {
    const auto t0 = Clock::now();
    IFO_TRY_STATUS(m_.edit([&](app::Scene& sc) { (*m_.context_params_in(sc))["wavelength"] = 1.0 + 0.37 * i; },
                           Edit::Checked));
    IFO_TRY(t, host_.frame());
    (void)t;
    ms.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
  }
  spdlog::info("measure-lambda: a wavelength change is on screen in {:.1f} ms (median of 5) at {}x{} ({}, {} lenses)",
               median(ms), m_.frame_width(), m_.frame_height(), m_.context(), m_.scene().lenses.size());
  return Ok{};
}

Status Script::run(const std::string& line) {
  std::istringstream in(line);
  std::string cmd;
  in >> cmd;
  auto bad = [&] { return input_error(fmt::format("{}: cannot run '{}'", file_, line)); };
  auto view = [&](const std::function<void(app::Scene&)>& f) { return m_.edit(f, Edit::View); };
  auto modes = [&](const std::function<void(app::Scene&)>& f) { return m_.edit(f, Edit::Checked); };
  if (cmd == "wait") {
    int n = 0;
    if (!(in >> n) || n < 0) return bad();
    wait_frames_ = n;
  } else if (cmd == "wait-drag") {
    waiting_input_ = true;
    wait_inputs_ = 0;
    waiting_since_ = Clock::now();
  } else if (cmd == "wait-edits") {
    // Until N edits of the scene in all were made since the script began, by the panel or the
    // mouse (at most 30 s): a count, so that an edit made before the wait is reached still counts.
    int n = 0;
    if (!(in >> n) || n < 1) return bad();
    wait_edits_ = edits_at_start_ + n;
    waiting_since_ = Clock::now();
  } else if (cmd == "wait-input") {
    // Until the window system has delivered N drags or placed points in all (at most 30 s).
    if (!(in >> wait_inputs_) || wait_inputs_ < 1) return bad();
    waiting_input_ = true;
    waiting_since_ = Clock::now();
  } else if (cmd == "mode") {
    std::string m;
    in >> m;
    if (Status st = m_.set_context(m); !st) return input_error(fmt::format("{}: {}", file_, st.error().message));
  } else if (cmd == "lens") {
    std::string what;
    in >> what;
    if (what == "add") {
      app::LensSpec l;
      if (!(in >> l.mode >> l.cx >> l.cy >> l.r)) return bad();
      for (const auto& m : m_.scene().modes)
        if (m.name == l.mode) l.params = m.params;
      return modes([&](app::Scene& sc) { sc.lenses.push_back(l); });
    }
    size_t i = 0;
    if (!(in >> i) || i >= m_.scene().lenses.size()) return bad();
    app::LensSpec l = m_.scene().lenses[i];
    if (what == "move") {
      if (!(in >> l.cx >> l.cy)) return bad();
    } else if (what == "resize") {
      if (!(in >> l.r)) return bad();
    } else if (what == "set") {  // a lens's own parameter, as its panel sets it
      std::string key;
      double value = 0;
      if (!(in >> key >> value)) return bad();
      l.params[key] = value;
    } else if (what == "remove") {
      return modes([&](app::Scene& sc) { sc.lenses.erase(sc.lenses.begin() + long(i)); });
    } else {
      return bad();
    }
    return modes([&](app::Scene& sc) { sc.lenses[i] = l; });
  } else if (cmd == "slab") {
    std::string a;
    in >> a;
    if (a == "off") return modes([](app::Scene& sc) { sc.slicer.reset(); });
    scene::SlicerSpec sp;
    const auto centre = parse_double(a);
    if (!centre || !(in >> sp.thickness)) return bad();
    sp.center = *centre;
    return modes([&](app::Scene& sc) { sc.slicer = sp; });
  } else if (cmd == "slab-plane") {
    int k = 0;
    double pos = 0;
    if (!m_.scene().slicer || !(in >> k >> pos) || (k != 0 && k != 1)) return bad();
    return modes([&](app::Scene& sc) {
      auto pl = slab_planes(*sc.slicer);
      pl[size_t(k)] = pos;
      set_slab_planes(*sc.slicer, pl[0], pl[1], 1e-3);
    });
  } else if (cmd == "orbit") {
    double da = 0, de = 0;
    if (!(in >> da >> de)) return bad();
    m_.orbit(da, de);
  } else if (cmd == "view") {
    std::string v;
    in >> v;
    // (checked here, as the command line's --view is: the session builds its camera from it)
    if (!v.empty()) {
      if (auto c = scene::axis_view({1, 1, 1}, v); !c) return input_error(fmt::format("{}: {}", file_, c.error().message));
    }
    return view([&](app::Scene& sc) { sc.camera.view = v; });
  } else if (cmd == "ortho") {
    std::string a;
    in >> a;
    return view([&](app::Scene& sc) { sc.camera.orthographic = a == "on"; });
  } else if (cmd == "zoom") {
    double f = 1;
    if (!(in >> f) || !(f > 0)) return bad();
    m_.zoom(f);
  } else if (cmd == "pan") {
    double dx = 0, dy = 0;
    if (!(in >> dx >> dy)) return bad();
    m_.pan(dx, dy);
  } else if (cmd == "tf-opacity") {
    size_t i = 0;
    double a = 0;
    auto pts = m_.scene().transfer_function.points();
    if (!(in >> i >> a) || i >= pts.size()) return bad();
    pts[i].rgba[3] = a;
    return m_.set_transfer_function(pts);
  } else if (cmd == "index-scale") {
    double f = 0;
    if (!(in >> f) || !std::isfinite(f)) return bad();
    std::vector<std::pair<double, double>> curve = m_.index_curve();
    for (auto& [D, v] : curve) v *= f;
    return m_.set_index_map(curve);
  } else if (cmd == "wl-point") {
    double u = 0, v = 0;
    if (!(in >> u >> v)) return bad();
    return m_.add_wavelength_point(u, v);
  } else if (cmd == "wl-set") {
    size_t i = 0;
    double l = 0;
    const nlohmann::json* pts = m_.wavelength_points();
    if (!pts || !(in >> i >> l) || i >= pts->size() || !(l > 0)) return bad();
    return modes([&](app::Scene& sc) { (*m_.wavelength_points_in(sc))[i][2] = l; });
  } else if (cmd == "set" || cmd == "edit") {
    // `set`: a script's own change (a failure stops the script); `edit`: the same change as the
    // panel makes it (a failure is shown in the panel and undone).
    std::string key, value;
    if (!(in >> key >> value) || !m_.context_params()) return bad();
    nlohmann::json v = "auto";
    if (value != "auto") {
      const auto x = parse_double(value);
      if (!x) return bad();
      v = *x;
    }
    return m_.edit([&](app::Scene& sc) { (*m_.context_params_in(sc))[key] = v; },
                   cmd == "edit" ? Edit::Modes : Edit::Checked);
  } else if (cmd == "drag") {
    double dx = 0, dy = 0;
    if (!(in >> dx >> dy)) return bad();
    input_.drag_by(dx, dy);
  } else if (cmd == "grab") {
    // The window as shown (image, panels, markers), on the next frame.
    std::string f;
    if (!(in >> f)) return bad();
    if (!host_.can_grab()) return input_error("this window system's swapchain cannot be read back (grab)");
    host_.grab_next(f);
  } else if (cmd == "record") {
    // The image's area alone, unless `window` asks for the window as shown (the panel too).
    std::string f, what;
    if (!(in >> f)) return bad();
    in >> what;
    if (!what.empty() && what != "window") return bad();
    if (!host_.can_grab()) return input_error("this window system's swapchain cannot be read back (record)");
    IFO_TRY_STATUS(host_.record(f == "stop" ? std::string() : f, what == "window"));
  } else if (cmd == "panel") {
    std::string a;
    in >> a;
    if (a != "on" && a != "off") return bad();
    host_.panel().show(a == "on");
  } else if (cmd == "open" || cmd == "close") {
    std::string section;
    std::getline(in, section);
    section.erase(0, section.find_first_not_of(' '));
    if (cmd == "open") host_.panel().open(section);
    else host_.panel().close(section);
  } else if (cmd == "dock") {
    std::string side;
    in >> side;
    if (side != "left" && side != "right") return bad();
    host_.panel().dock_left(side == "left");
  } else if (cmd == "resize") {
    // The window (as a user's drag of its corner would); the next frames follow its new size.
    int w = 0, h = 0;
    if (!(in >> w >> h) || w < 64 || h < 64 || w > 8192 || h > 8192) return bad();
    host_.resize_window(w, h);
    wait_frames_ = 2;  // let the window system deliver the new size
  } else if (cmd == "screenshot") {
    std::string f;
    if (!(in >> f)) return bad();
    return m_.screenshot(f);
  } else if (cmd == "save") {
    std::string f;
    if (!(in >> f)) return bad();
    return m_.save_scene(f);
  } else if (cmd == "locate") {
    // Tests that click the panel through the window system: where a button is (window pixels,
    // "x y" written to FILE).
    std::string label, f;
    if (!(in >> label >> f)) return bad();
    const auto at = host_.panel().place_of(label);
    if (!at) return input_error(fmt::format("{}: the panel shows no button '{}'", file_, label));
    return write_file_atomically(f, fmt::format("{} {}\n", std::lround((*at)[0]), std::lround((*at)[1])));
  } else if (cmd == "load") {
    std::string f;
    if (!(in >> f)) return bad();
    return host_.load_scene(f);
  } else if (cmd == "measure-drag" || cmd == "measure-frame") {
    int n = 0;
    if (!(in >> n) || n < 1) return bad();
    return cmd == "measure-drag" ? measure_drag(n) : measure_frame(n);
  } else if (cmd == "measure-lambda") {
    return measure_lambda();
  } else if (cmd == "copy") {
    // Tests of hot reload: replace a shader file as an editor would.
    std::string from, to;
    if (!(in >> from >> to)) return bad();
    std::error_code ec;
    const auto before = fs::exists(to, ec) ? fs::last_write_time(to, ec) : fs::file_time_type{};
    fs::copy_file(from, to, fs::copy_options::overwrite_existing, ec);
    if (ec) return input_error(fmt::format("{}: cannot copy {} to {} ({})", file_, from, to, ec.message()));
    if (fs::last_write_time(to, ec) <= before) fs::last_write_time(to, before + std::chrono::seconds(1), ec);
  } else if (cmd == "contrast") {
    // auto | mode | LO HI (the context's window), as the panel sets it.
    std::string a;
    if (!(in >> a)) return bad();
    if (a == "auto" || a == "mode") {
      const auto c = a == "auto" ? app::Scene::Contrast::Auto : app::Scene::Contrast::Mode;
      IFO_TRY_STATUS(view([&](app::Scene& sc) { sc.display_contrast = c; }));
    } else {
      double hi = 0;
      const double lo = std::strtod(a.c_str(), nullptr);
      if (!(in >> hi) || !(hi > lo)) return bad();
      IFO_TRY_STATUS(view([&](app::Scene& sc) {
        sc.display_contrast = app::Scene::Contrast::Window;
        sc.display_window = {lo, hi};
      }));
    }
  } else if (cmd == "wait-file") {
    // Until FILE exists (at most 60 s): a test's driver says so when its clicks are done.
    std::string f;
    if (!(in >> f)) return bad();
    wait_file_ = f;
    waiting_since_ = Clock::now();
  } else if (cmd == "sleep") {
    int ms = 0;
    if (!(in >> ms) || ms < 0 || ms > 60000) return bad();
    std::this_thread::sleep_for(std::chrono::milliseconds(ms));
  } else if (cmd == "expect-error") {
    // Tests of hot reload and of refused edits: the last frame's error, or the last edit's, must
    // contain TEXT (the viewer goes on).
    std::string text;
    std::getline(in, text);
    text.erase(0, text.find_first_not_of(' '));
    if (m_.render_error().find(text) == std::string::npos && m_.edit_error().find(text) == std::string::npos)
      return input_error(fmt::format("{}: expected an error containing '{}', got '{}'", file_, text,
                                     m_.render_error().empty() ? m_.edit_error() : m_.render_error()));
  } else if (cmd == "memory") {
    // Tests of long sessions: what the process and the renderer hold now.
    std::string label;
    in >> label;
    const render::ResourceStats st = m_.session().renderer->resource_stats();
    spdlog::info("memory {}: rss {} KiB, device {} KiB, graph images {} ({} KiB), read-back buffers {} ({} KiB), "
                 "pipelines {}, graph records {}",
                 label, resident_kib(), gpu::device_memory_in_use() >> 10, st.images, st.image_bytes >> 10, st.buffers,
                 st.buffer_bytes >> 10, st.pipelines, st.graph_records);
  } else if (cmd == "quit") {
    host_.quit();
  } else {
    return bad();
  }
  return Ok{};
}

}  // namespace interfero::ui
