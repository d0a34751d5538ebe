#include "commands.hpp"
#include <interfero/app/phase_check.hpp>

#include <interfero/app/assets.hpp>

#include <interfero/io/image_io.hpp>
#include <interfero/io/nrrd.hpp>
#include <interfero/gpu/context.hpp>
#include <interfero/render/composite.hpp>
#include <interfero/render/volume_texture.hpp>
#include <interfero/io/volume_io.hpp>
#include <interfero/app/medium.hpp>
#include <interfero/app/phantom.hpp>

#include <nlohmann/json.hpp>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <tuple>

namespace interfero::tool {

Status cmd_render(const GlobalOptions& g, const RenderOptions& r, const std::string& out_dir, bool opd_map,
                  int turntable, const std::string& movie_file, const io::MovieOptions& movie_options) {
  if (turntable < 0 || turntable > 3600) return input_error("--turntable: 1 to 3600 frames");
  if (!movie_file.empty() && turntable == 0) return input_error("--movie: give --turntable N, the frames it encodes");
  IFO_TRY(s, open_session(g, r));
  // A split render (mpirun): every process renders its slab, rank 0 has the frame and writes it.
  const Collective& procs = r.processes ? *r.processes : Collective::single();
  const bool writes = procs.rank() == 0;
  auto render_frame = [&]() -> Result<render::Frame> {
    auto frame = s.renderer->render(s.frame, written_outputs(s));
    IFO_TRY_STATUS(procs.agree_on(frame));
    return frame;
  };
  if (turntable > 0) {
    // N frames around the volume's vertical axis (+z), PNG only: DIR/<mode>-NNN.png. An
    // auto-contrast is chosen on the first frame and kept, so the movie does not flicker.
    std::vector<std::pair<float, float>> ranges;
    std::unique_ptr<io::MovieWriter> movie;
    for (int f = 0; f < turntable; ++f) {
      s.set_azimuth_offset(360.0 * f / turntable);
      IFO_TRY(frame, render_frame());
      if (!writes) continue;
      auto& images = frame.images;
      if (f == 0) {
        apply_auto_contrast(s, images);
        for (const auto& img : images) ranges.emplace_back(img.display_lo, img.display_hi);
      }
      for (size_t i = 0; i < images.size() && i < ranges.size(); ++i)
        std::tie(images[i].display_lo, images[i].display_hi) = ranges[i];
      const std::string num = fmt::format("{:03d}", f);
      std::error_code ec;
      std::filesystem::create_directories(out_dir, ec);
      for (const auto& img : images)
        if (img.region.kind == IFO_REGION_FULL)
          IFO_TRY_STATUS(io::write_png(std::filesystem::path(out_dir) / (img.mode + "-" + num + ".png"), img.width,
                                       img.height, img.rgba, img.display_lo, img.display_hi, {{"Software", "interfero"}},
                                       s.inputs));
      if (!s.scene.lenses.empty()) {
        IFO_TRY_STATUS(write_composite(s, images, out_dir, "composite-" + num, false));
      }
      if (!movie_file.empty()) {
        // The movie encodes the PNG frame just written: the context mode's, or the composite.
        const std::filesystem::path png =
            std::filesystem::path(out_dir) / ((s.scene.lenses.empty() ? s.context : std::string("composite")) + "-" + num + ".png");
        IFO_TRY(shown, io::read_png(png));
        if (!movie) {
          IFO_TRY(opened, io::MovieWriter::open(movie_file, shown.width, shown.height, movie_options, s.inputs));
          movie = std::move(opened);
        }
        IFO_TRY_STATUS(movie->add(shown));
      }
    }
    if (movie) {
      IFO_TRY_STATUS(movie->finish());
      spdlog::info("wrote {}: {} frames of {} at {} frames a second (H.264, crf {})", movie_file, movie->frames(),
                   s.scene.lenses.empty() ? s.context : std::string("the composite"), movie_options.fps, movie_options.crf);
    }
    if (writes) spdlog::info("wrote {} turntable frames per mode to {}", turntable, out_dir);
    return check_validation(s);
  }
  // Read back: what is written (the full-frame images; a lens shows only in the composite, which is
  // composited on the device).
  IFO_TRY(frame, render_frame());
  if (!writes) return check_validation(s);
  auto& images = frame.images;
  apply_auto_contrast(s, images);
  for (const auto& img : images) {
    if (img.region.kind != IFO_REGION_FULL) continue;  // lens instances appear in the composite
    warn_if_phase_lost(img);
    IFO_TRY_STATUS(write_mode_outputs(s, img, out_dir, img.mode, opd_map));
    spdlog::info("wrote {}/{}.png and .exr ({}x{})", out_dir, img.mode, img.width, img.height);
  }
  if (!s.scene.lenses.empty()) {
    IFO_TRY_STATUS(write_composite(s, images, out_dir, "composite"));
    spdlog::info("wrote {}/composite.png and .exr ({} lenses over {})", out_dir, s.scene.lenses.size(), s.context);
  }
  return check_validation(s);
}

Status cmd_info(const std::string& file, bool json, const std::string& channel) {
  io::VolumeFileInfo fi;
  IFO_TRY(ch, parse_channel(channel));
  IFO_TRY(v, io::open_volume(file, &fi, nullptr, {ch}));
  const auto st = scene::compute_stats(v);
  const auto medium = app::estimate_medium(v, st);
  // Where the format stores statistics, print both and warn when they disagree with the data.
  std::vector<std::string> disagree;
  if (fi.header_stats) {
    const double tol = 1e-3 * std::max(st.max - st.min, 1e-30);
    const auto& h = *fi.header_stats;
    if (std::abs(h.dmin - st.min) > tol) disagree.push_back(fmt::format("DMIN {} vs data min {}", h.dmin, st.min));
    if (std::abs(h.dmax - st.max) > tol) disagree.push_back(fmt::format("DMAX {} vs data max {}", h.dmax, st.max));
    if (std::abs(h.dmean - st.mean) > tol) disagree.push_back(fmt::format("DMEAN {} vs data mean {}", h.dmean, st.mean));
    if (h.rms > 0 && std::abs(h.rms - st.std) > tol) disagree.push_back(fmt::format("RMS {} vs data std {}", h.rms, st.std));
    for (const auto& d : disagree) spdlog::warn("{}: the header's statistics disagree with the data: {}", file, d);
  }
  // What rendering it will take: the device's limits decide single image or bricks.
  gpu::DeviceLimits limits{4096, 1ull << 31, 1ull << 31};  // lavapipe's, when no device can be opened
  bool assumed = true;
  if (auto ctx = gpu::Context::create({false, ""}); ctx) {
    limits = ctx.value()->limits();
    assumed = false;
  }
  IFO_TRY(plan, render::plan_device_volume(limits, v, {}));
  const uint64_t device_bytes = plan.texel_bytes;
  const std::string memory =
      plan.layout.pieces() == 1
          ? fmt::format("{:.1f} MiB, one 3D image", double(plan.texel_bytes) / (1 << 20))
          : fmt::format("{:.1f} MiB of texels in {} bricks along {}; {} ({:.1f} MiB resident){}",
                        double(plan.texel_bytes) / (1 << 20), plan.layout.pieces(), "xyz"[plan.layout.axis],
                        plan.streamed ? fmt::format("streamed through {} slot(s)", plan.slots) : "all resident",
                        double(plan.resident_bytes) / (1 << 20), assumed ? " [assumed device limits]" : "");
  if (json) {
    nlohmann::json j = {{"file", file},
                        {"dims", v.dims},
                        {"spacing", v.spacing},
                        {"unit", v.unit},
                        {"type", scene::voxel_type_name(v.type)},
                        {"min", st.min},
                        {"max", st.max},
                        {"mean", st.mean},
                        {"std", st.std},
                        {"nonfinite", st.nonfinite},
                        {"device_bytes", device_bytes},
                        {"bricks", plan.layout.pieces()},
                        {"streamed", plan.streamed},
                        {"resident_bytes", plan.resident_bytes},
                        {"host_bytes", v.data.size()},  // (streamed bricks are converted from it: no texel copy)
                        {"mapped", bool(v.mapped)},
                        {"format", fi.format},
                        {"gzip", fi.gzip},
                        {"notes", fi.notes}};
    j["medium"] = {{"median", medium.median}, {"spread", medium.noise}, {"level", medium.level}, {"usable", medium.usable}};
    if (fi.metaimage)
      j["metaimage"] = {{"ndims", fi.metaimage->ndims},
                        {"channels", fi.metaimage->channels},
                        {"offset", fi.metaimage->offset},
                        {"transform_matrix", fi.metaimage->matrix},
                        {"anatomical_orientation", fi.metaimage->orientation},
                        {"data_file", fi.metaimage->data_file},
                        {"compressed", fi.metaimage->compressed}};
    if (fi.header_stats)
      j["header_stats"] = {{"dmin", fi.header_stats->dmin},
                           {"dmax", fi.header_stats->dmax},
                           {"dmean", fi.header_stats->dmean},
                           {"rms", fi.header_stats->rms},
                           {"disagree", disagree}};
    std::printf("%s\n", j.dump(2).c_str());
  } else {
    std::printf("file        %s\n", file.c_str());
    std::printf("format      %s%s\n", fi.format.c_str(), fi.gzip ? " (gzip)" : "");
    std::printf("dimensions  %lld x %lld x %lld voxels\n", (long long)v.dims[0], (long long)v.dims[1],
                (long long)v.dims[2]);
    std::printf("spacing     %g x %g x %g %s\n", v.spacing[0], v.spacing[1], v.spacing[2], v.unit.c_str());
    std::printf("type        %s\n", scene::voxel_type_name(v.type));
    std::printf("min/max     %g / %g\n", st.min, st.max);
    std::printf("mean/std    %g / %g\n", st.mean, st.std);
    if (st.nonfinite) std::printf("non-finite  %llu voxels\n", (unsigned long long)st.nonfinite);
    // (the default index map's zero: app/medium.hpp)
    if (medium.usable) std::printf("medium      %s\n", medium.describe().c_str());
    else std::printf("medium      none at the border (median %g): the default index map starts at the minimum\n", medium.median);
    if (fi.header_stats)
      std::printf("header      DMIN %g DMAX %g DMEAN %g RMS %g%s\n", fi.header_stats->dmin, fi.header_stats->dmax,
                  fi.header_stats->dmean, fi.header_stats->rms, disagree.empty() ? " (agrees with the data)" : " (disagrees: see the warnings)");
    if (fi.metaimage) {
      const auto& m = *fi.metaimage;
      std::printf("data        %s%s\n", m.data_file.c_str(), m.compressed ? " (zlib)" : "");
      std::printf("offset      %g %g %g\n", m.offset[0], m.offset[1], m.offset[2]);
      std::printf("transform   %g %g %g / %g %g %g / %g %g %g\n", m.matrix[0], m.matrix[1], m.matrix[2], m.matrix[3],
                  m.matrix[4], m.matrix[5], m.matrix[6], m.matrix[7], m.matrix[8]);
      if (!m.orientation.empty()) std::printf("orientation %s\n", m.orientation.c_str());
    }
    for (const auto& n : fi.notes) std::printf("note        %s\n", n.c_str());
    std::printf("on device   %s\n", memory.c_str());
    if (v.mapped)
      std::printf("in memory   mapped from the file (%.1f MiB, its pages read as they are used)\n",
                  double(v.voxels().size()) / (1 << 20));
    else
      std::printf("in memory   %.1f MiB%s\n", double(v.data.size()) / (1 << 20),
                  plan.streamed ? " (the volume; streamed bricks are converted from it as they are uploaded)" : "");
  }
  return Ok{};
}

Status cmd_phantom(const std::string& name, int64_t size, const std::string& out) {
  IFO_TRY(v, app::make_phantom(name, size));
  const bool gz = out.size() > 3 && out.compare(out.size() - 3, 3, ".gz") == 0;
  IFO_TRY_STATUS(io::write_nrrd(out, v, gz));
  spdlog::info("wrote phantom {} ({}^3 {}) to {}", name, size, scene::voxel_type_name(v.type), out);
  return Ok{};
}

namespace {
double percentile(std::vector<double> v, double p) {
  std::sort(v.begin(), v.end());
  if (v.empty()) return 0;
  const double x = p * double(v.size() - 1);
  const size_t i = size_t(x);
  const double w = x - double(i);
  return i + 1 < v.size() ? v[i] * (1 - w) + v[i + 1] * w : v[i];
}
}  // namespace

namespace {
// Times `frames` renders after `warmup`, turning the camera 1 degree of azimuth every frame.
Result<BenchResult> time_frames(Session& s, const std::string& label, const BenchOptions& b,
                                std::vector<render::ModeImage>* last = nullptr) {
  std::vector<double> ms;
  for (int i = 0; i < b.warmup + b.frames; ++i) {
    s.set_azimuth_offset(double(i));  // nothing cached is reused
    const auto t0 = std::chrono::steady_clock::now();
    IFO_TRY(images, s.renderer->render(s.frame));  // ends with the images read back to the host
    const auto t1 = std::chrono::steady_clock::now();
    if (i >= b.warmup) ms.push_back(std::chrono::duration<double, std::milli>(t1 - t0).count());
    if (last && i == b.warmup) *last = std::move(images);
  }
  const render::RenderCounters c = s.renderer->counters();
  return BenchResult{label, percentile(ms, 0.5), percentile(ms, 0.9), b.frames, c.barriers_last_frame,
                     c.barriers_last_frame - c.compute_barriers_last_frame + c.dispatches_last_frame};
}
}  // namespace

Result<BenchResult> run_bench_current(Session& s, const BenchOptions& b, const std::string& label) {
  auto r = time_frames(s, label, b);
  s.set_azimuth_offset(0);
  return r;
}

Result<std::vector<BenchResult>> run_bench(Session& s, const BenchOptions& b) {
  std::vector<BenchResult> results;
  const auto all_modes = s.scene.modes;
  for (const auto& m : all_modes) {
    // One mode at a time, so each figure is that mode's own frame.
    s.renderer->clear_modes();
    IFO_TRY(loaded, s.registry->load(m.name));
    IFO_TRY_STATUS(s.renderer->add_mode(*loaded, m.params.dump()));
    IFO_TRY(r, time_frames(s, m.name, b));
    results.push_back(r);
    const auto& noskip = bench_choices()["noskip_modes"];
    if (std::find(noskip.begin(), noskip.end(), m.name) != noskip.end()) {
      // The same frames without empty-space skipping (it is exact, so only the time differs).
      s.frame.skip_empty = false;
      auto nr = time_frames(s, m.name + ":noskip", b);
      s.frame.skip_empty = true;
      if (!nr) return nr.error();
      results.push_back(nr.value());
    }
    // A mode with one wavelength (its schema's `wavelength`, a length or auto), when only the
    // wavelength changes between frames (the camera stays): the rays must not be cast again, only
    // the interference pass runs.
    const plugin::ParamSchema* lambda = loaded->schema().find("wavelength");
    if (!lambda || lambda->type != "length_or_auto") continue;
    std::vector<double> ms;
    s.set_azimuth_offset(0);
    for (int i = 0; i < b.warmup + b.frames; ++i) {
      nlohmann::json p = m.params;
      p["wavelength"] = 0.5 + 0.001 * i;
      const auto t0 = std::chrono::steady_clock::now();
      s.renderer->clear_modes();
      IFO_TRY_STATUS(s.renderer->add_mode(*loaded, p.dump()));
      IFO_TRY(images, s.renderer->render(s.frame));
      const auto t1 = std::chrono::steady_clock::now();
      if (i >= b.warmup) ms.push_back(std::chrono::duration<double, std::milli>(t1 - t0).count());
    }
    results.push_back({m.name + ":lambda", percentile(ms, 0.5), percentile(ms, 0.9), b.frames});
  }
  if (!s.scene.lenses.empty()) {
    // The composite frame: the context plus every lens, each lens cast only inside its region.
    auto timed = [&](const std::string& m) {
      return std::find_if(results.begin(), results.end(), [&](const BenchResult& r) { return r.mode == m; });
    };
    double lens_full = 0;
    for (const auto& l : s.scene.lenses) {
      if (timed(l.mode) == results.end()) {
        s.renderer->clear_modes();
        IFO_TRY(loaded, s.registry->load(l.mode));
        IFO_TRY_STATUS(s.renderer->add_mode(*loaded, l.params.dump()));
        IFO_TRY(r, time_frames(s, l.mode, b));
        results.push_back(r);
      }
      lens_full += timed(l.mode)->median_ms;
    }
    s.renderer->clear_modes();
    for (const auto& m : all_modes)
      if (m.name == s.context) {
        IFO_TRY(loaded, s.registry->load(m.name));
        IFO_TRY_STATUS(s.renderer->add_mode(*loaded, m.params.dump()));
      }
    IFO_TRY_STATUS(add_lenses(s));
    IFO_TRY(comp, time_frames(s, "composite", b));
    results.push_back(comp);
    const auto ctx = timed(s.context);
    if (ctx != results.end() && lens_full > 0)
      spdlog::info("lenses add {:.2f} ms over the context alone: {:.1f} % of what their modes cost over the full image",
                   comp.median_ms - ctx->median_ms, 100.0 * (comp.median_ms - ctx->median_ms) / lens_full);
  }
  s.renderer->clear_modes();
  s.set_azimuth_offset(0);
  return results;
}

Result<Ceiling> run_ceiling(Session& s, const BenchOptions& b) {
  s.renderer->clear_modes();
  IFO_TRY(loaded, s.registry->load(bench_choices()["ceiling_mode"].get<std::string>()));
  IFO_TRY_STATUS(s.renderer->add_mode(*loaded, "{}"));
  s.frame.bare_sampling = true;
  std::vector<render::ModeImage> first;
  auto r = time_frames(s, "ceiling", b, &first);
  s.frame.bare_sampling = false;
  s.renderer->clear_modes();
  s.set_azimuth_offset(0);
  if (!r) return r.error();
  Ceiling c;
  c.timing = r.value();
  // The bare loop writes each ray's path length (length units) into the second channel.
  const double step = s.frame.step_voxels * s.volume->min_spacing();
  if (!first.empty())
    for (size_t i = 1; i < first.front().rgba.size(); i += 4) {
      const double len = first.front().rgba[i];
      if (len > 0) c.samples_per_frame += std::ceil(len / step - 1e-6);
    }
  return c;
}

Status cmd_bench(const GlobalOptions& g, const RenderOptions& r, const BenchOptions& b) {
  if (b.frames < 1 || b.frames > 100000) return input_error("--frames must be 1 to 100000");
  IFO_TRY(s, open_session(g, r));
  IFO_TRY(results, run_bench(s, b));
  IFO_TRY(ceiling, run_ceiling(s, b));
  if (b.json) {
    nlohmann::json j;
    j["modes"] = nlohmann::json::object();
    for (const auto& res : results)
      j["modes"][res.mode] = {{"median_ms", res.median_ms},
                              {"p90_ms", res.p90_ms},
                              {"frames", res.frames},
                              {"ratio_to_ceiling", res.median_ms / ceiling.timing.median_ms},
                              {"barriers_per_frame", res.barriers},
                              {"barriers_per_frame_one_per_dispatch", res.barriers_one_per_dispatch}};
    j["ceiling"] = {{"median_ms", ceiling.timing.median_ms},
                    {"p90_ms", ceiling.timing.p90_ms},
                    {"samples_per_frame", ceiling.samples_per_frame},
                    {"msamples_per_s", ceiling.msamples_per_s()}};
    j["size"] = {s.frame.width, s.frame.height};
    j["volume"] = s.volume_label;
    j["device"] = s.ctx->device_name();
    j["step_voxels"] = s.frame.step_voxels;
    std::printf("%s\n", j.dump(2).c_str());
  } else {
    std::printf("%dx%d, %s, step %g voxel, %d frames after %d warm-up, device %s\n", s.frame.width, s.frame.height,
                s.volume_label.c_str(), s.frame.step_voxels, b.frames, b.warmup, s.ctx->device_name().c_str());
    // (barriers: a frame's; "1/dispatch": as many with one after every dispatch, as before the frame
    // graph ordered the passes)
    std::printf("%-11s %10s %10s %12s %9s %11s\n", "mode", "median ms", "p90 ms", "/ ceiling", "barriers", "1/dispatch");
    for (const auto& res : results)
      std::printf("%-11s %10.2f %10.2f %12.2f %9llu %11llu\n", res.mode.c_str(), res.median_ms, res.p90_ms,
                  res.median_ms / ceiling.timing.median_ms, static_cast<unsigned long long>(res.barriers),
                  static_cast<unsigned long long>(res.barriers_one_per_dispatch));
    std::printf("%-11s %10.2f %10.2f %12s  bare trilinear sampling of the same rays: %.0f M samples/s\n", "ceiling",
                ceiling.timing.median_ms, ceiling.timing.p90_ms, "1.00", ceiling.msamples_per_s());
  }
  return check_validation(s);
}

Status cmd_demo(const GlobalOptions& g, const RenderOptions& r, const std::string& out_dir) {
  IFO_TRY(s, open_session(g, r));
  IFO_TRY(frame, s.renderer->render(s.frame, written_outputs(s)));
  auto& images = frame.images;
  apply_auto_contrast(s, images);
  for (const auto& img : images)
    if (img.region.kind == IFO_REGION_FULL) IFO_TRY_STATUS(write_mode_outputs(s, img, out_dir, img.mode));
  if (!s.scene.lenses.empty()) {
    IFO_TRY_STATUS(write_composite(s, images, out_dir, "composite"));
  }
  BenchOptions b;
  b.frames = 10;
  b.warmup = 2;
  IFO_TRY(results, run_bench(s, b));
  std::printf("demo: %s, %dx%d pixels, step %g voxel, on %s\n", s.volume_label.c_str(), s.frame.width, s.frame.height,
              s.frame.step_voxels, s.ctx->device_name().c_str());
  std::printf("%-11s %10s %10s  %s\n", "mode", "median ms", "p90 ms", "wrote");
  for (const auto& res : results) {
    if (res.mode.find(':') != std::string::npos) {
      const bool noskip = res.mode.find(":noskip") != std::string::npos;
      std::printf("%-11s %10.2f %10.2f  %s\n", res.mode.c_str(), res.median_ms, res.p90_ms,
                  noskip ? "(the same frames without empty-space skipping)"
                         : "(only the wavelength changes between frames)");
      continue;
    }
    std::printf("%-11s %10.2f %10.2f  %s/%s.png, %s/%s.exr\n", res.mode.c_str(), res.median_ms, res.p90_ms,
                out_dir.c_str(), res.mode.c_str(), out_dir.c_str(), res.mode.c_str());
  }
  return check_validation(s);
}

}  // namespace interfero::tool
