// The `interfero` command: render, bench, info, phantom, demo.
// Exit codes: 0 success; 1 bad input or arguments (one `error:` line on stderr); 2 internal failure.
#include "bench_readers.hpp"
#include "bench_table.hpp"
#include <interfero/ui/viewer.hpp>
#include "commands.hpp"
#include "fault_signals.hpp"
#include "mpi_collective.hpp"

#include <CLI/CLI.hpp>
#include <interfero/core/atomic_file.hpp>
#include <interfero/plugin/mode_registry.hpp>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include <cstdio>
#include <cstdlib>

using namespace interfero;

namespace {

int report(const Error& e) {
  std::fprintf(stderr, "error: %s\n", e.message.c_str());
  return e.kind == ErrorKind::Input ? 1 : 2;
}

// The modes on the search path and their parameters, from their schemas (render --help).
std::string modes_help() {
  interfero::plugin::ModeRegistry registry(interfero::plugin::ModeRegistry::default_search_dirs());
  std::string s = "\nModes (set their parameters in the scene or with --param MODE.KEY=VALUE):\n";
  for (const auto& name : registry.available()) {
    auto loaded = registry.load(name);
    s += loaded ? loaded.value()->schema().help(name) : "  " + name + ": " + loaded.error().message + "\n";
  }
  return s;
}

void add_render_options(CLI::App* c, tool::RenderOptions& r, bool with_view) {
  c->footer(modes_help);
  c->add_option("scene", r.scene_file, "Scene file (JSON); default: the bundled cell specimen");
  c->add_option("--volume", r.volume_file, "Volume file (any format `interfero info` reads), overriding the scene's");
  c->add_option("--mode", r.modes, "Mode to render (repeatable); the modes found and their parameters are listed below")
      ->take_all();
  c->add_option("--param", r.params,
                "A mode's parameter (repeatable): MODE.KEY=VALUE, VALUE as JSON or a bare word, checked against the "
                "mode's schema (the modes and their parameters are listed below)")
      ->take_all();
  c->add_option("--size", r.size, "Output size WxH in pixels (default 640x480; an axis view: the volume's cross-section)");
  if (with_view)
    c->add_option("--view", r.view,
                  "Orthographic view along an axis: +x -x +y -y +z -z (+z: image x along +x, rows down along +y)");
  c->add_option("--channel", r.channel,
                "A multi-channel image's channel to read: an index from 0, or R, G, B (an OME-Zarr store's c axis)");
  c->add_option("--time", r.time, "An OME-Zarr store's time point (index along its t axis; default 0)")
      ->check(CLI::NonNegativeNumber);
  c->add_option("--map-above", r.map_above_mb,
                "Raw data files (with a JSON sidecar), raw NRRD data and MRC files larger than this many MB are mapped, "
                "not read, where their voxels can be used as they lie: no copy, and a volume larger than memory renders "
                "(default: half the host's memory; 0: never); larger files of other layouts (gzip NRRD and NIfTI, "
                "converted types, the other byte order, permuted MRC, compressed TIFF) are decoded once into the "
                "decode cache and mapped from there")
      ->check(CLI::NonNegativeNumber);
  c->add_option("--nonfinite", r.nonfinite, "NaN/Inf voxels: error (default) or zero (replace, with a warning)");
  c->add_option("--storage", r.storage,
                "Device storage of float data: auto (the default: R16 where its rounding is far below what the "
                "scene's modes need and R32F would stream bricks, else R32F; the choice and its figures are logged), "
                "r16 (quantised over the data range) or float (R32F, exact)");
  c->add_option("--device-mb", r.device_mb,
                "Device memory the volume's bricks may hold at once, MB (default: 3/4 of the largest heap); a larger "
                "volume streams its bricks");
  c->add_option("--host-memory", r.host_memory_mb,
                "Host memory the volume may take, MB (default: half the host's): larger files are mapped where their "
                "voxels lie as kept (raw, raw NRRD, MRC, NIfTI, uncompressed TIFF), else decoded once into the decode "
                "cache ($XDG_CACHE_HOME/interfero) and mapped from there; on a CPU device (lavapipe) the resident bricks and their "
                "upload buffer count against it, so a volume larger than it streams through it");
  c->add_option("--brick-mb", r.brick_mb,
                "Cut the volume into bricks of at most this many MB on the device (default: only when it does not "
                "fit one image; a small value forces bricks, for tests)");
  c->add_option("--level", r.level,
                "Render this level of the volume's pyramid: each level halves every axis (the mean of 2x2x2 voxels; "
                "the box stays the same). Default 0, full resolution; a large file's levels are built once into the "
                "decode cache. `bench --levels` measures what each costs in OPD")
      ->check(CLI::NonNegativeNumber);
  c->add_option("--step", r.step_voxels, "Ray step in voxels of the smallest spacing (default 1)");
  c->add_option("--termination-alpha", r.termination_alpha,
                "Front-to-back compositing stops where the accumulated opacity reaches this (default 0.999; 1: "
                "never early, as a render split over processes needs to equal one process's to rounding)");
  c->add_option("--integrator", r.integrator,
                "How piecewise-linear channels (the OPD, X-ray attenuation) integrate: midpoint (a sample a step, "
                "like every channel) or exact (the trilinear field's integral through the map, at any step; "
                "docs/numerics.md)");
  c->add_option("--wavelength", r.wavelength,
                "Sets `wavelength` of every mode that takes it: lambda in the volume's length unit (the OPD's "
                "unit), or auto: the image's OPD range (1st to 99th percentile) spans lambda/4");
  c->add_option("--phase", r.phase, "Sets `phase_rad` of every mode that takes it: the phase-plate offset phi (rad), or auto (the specimen's OPD midpoint on the cosine's linear part)");
  c->add_option("--modulation", r.modulation,
                "Sets `modulation` of every mode that takes it: mu in [0, 1], the interference image's weight "
                "against DVR (1 = no DVR)");
  c->add_option("--shear", r.shear,
                "Sets `shear_voxels` and `shear_angle_deg` of every mode that takes them: AMOUNT[,ANGLE_DEG], "
                "voxels of the smallest spacing, degrees counter-clockwise from the image's +x axis on screen");
  c->add_option("--lens", r.lenses,
                "A lens (repeatable, later on top): MODE:circle:CX,CY,R or MODE:rect:X,Y,W,H, pixels of the output, "
                "origin top left; the context is the scene's first mode")
      ->take_all();
  c->add_option("--slab", r.slab,
                "Specimen slicer: CENTER,THICKNESS in length units along the slab normal, CENTER from the volume's "
                "centre (0 = the middle); only the slab is integrated");
  c->add_option("--slab-normal", r.slab_normal, "The slicer's normal NX,NY,NZ (default +z; snaps to an axis within 3 deg)");
  c->add_option("--wavelength-point", r.wavelength_points,
                "A control point X,Y,LAMBDA (repeatable; pixels, length units) of `wavelength_points` of every mode "
                "and lens that takes them")
      ->take_all();
  c->add_flag("--auto-contrast", r.auto_contrast,
              "PNGs map the 0.1st to 99.9th percentile of each image's luminance to black and white (the scene's "
              "png.auto_contrast; the EXR stays linear)");
  c->add_option("--index-contrast", r.index_contrast,
                "Index difference delta_n at the top of the data range (n = 1 + f(D), f linear from the medium's level, or the data's minimum with index_map.from \"minimum\"; "
                "default 0.03)");
}

}  // namespace

int main(int argc, char** argv) {
  // Ctrl-C or a kill: this process's temporaries go with it (core/atomic_file.hpp).
  remove_temporaries_on_signals();
  tool::install_fault_signals();  // a mapped file truncated under us: one error line, not SIGBUS
  // Under mpirun: the processes of a split render (render and bench only).
  const auto world = tool::MpiWorld::start_if_launched(argc, argv);
  CLI::App app{"Interfero: volumes seen the way phase-contrast and DIC microscopes see transparent specimens"};
  app.require_subcommand(1);
  tool::GlobalOptions g;
  app.add_flag("--validate", g.validate, "Run with the Khronos validation layer; any message fails the run");
  app.add_option("--device", g.device, "Vulkan device to use (substring of its name)");
  app.add_option("--log-level", g.log_level, "trace, debug, info, warn, error, off")
      ->check(CLI::IsMember({"trace", "debug", "info", "warn", "error", "off"}));
  app.fallthrough();

  tool::RenderOptions ro;
  std::string out_dir = "out";
  auto* render = app.add_subcommand("render", "Render each mode into DIR/<mode>.png and DIR/<mode>.exr");
  add_render_options(render, ro, true);
  render->add_option("--out", out_dir, "Output folder (default out)");
  bool opd_map = false;
  int turntable = 0;
  render->add_option("--turntable", turntable, "Write N frames around the volume's vertical axis: DIR/<mode>-NNN.png");
  std::string movie;
  io::MovieOptions movie_options;
  render->add_option("--movie", movie,
                     "With --turntable: also encode the turntable's frames (the context mode's, or the composite "
                     "with lenses) as H.264 into FILE.mp4");
  render->add_option("--fps", movie_options.fps, "The movie's frame rate (default 24)");
  render->add_option("--crf", movie_options.crf,
                     "The movie's quality: x264's constant rate factor, 0 (near lossless) to 51 (default 18)");
  render->add_flag("--opd-map", opd_map,
                   "Also write DIR/<mode>-opd.png: a false-colour map of the OPD (or dOPD), its range in the PNG text");

  tool::BenchOptions bo;
  auto* bench = app.add_subcommand("bench", "Median and p90 frame time per mode; the camera turns 1 degree a frame");
  add_render_options(bench, ro, true);
  bench->add_option("--frames", bo.frames, "Timed frames per mode (default 20, after 3 warm-up frames)");
  bench->add_flag("--json", bo.json, "Print one JSON object");
  std::string sweep, bench_out = "out/bench";
  bench->add_option("--sweep", sweep,
                    "step: render each mode at steps 2, 1, 0.5, 0.25 voxel (and the OPD/dOPD modes with the exact "
                    "integrator at 4, 2, 1); report ms per frame beside the error "
                    "against the exact reference; write DIR/sweep.csv and DIR/sweep.svg")
      ->check(CLI::IsMember({"step"}));
  bench->add_option("--out", bench_out, "Folder for the sweep's CSV and plot (default out/bench)");
  bool bench_readers = false, bench_table = false, bench_table_small = false, bench_levels = false;
  bench->add_flag("--levels", bench_levels,
                  "The scene's frame at each level of the volume's pyramid (up to 6), the same camera: frame time, and "
                  "each OPD/dOPD image's largest and RMS difference from full resolution (a fraction of its largest "
                  "value) with the largest and RMS colour difference");
  bench->add_flag("--table", bench_table,
                  "The method's timing table: the modes of assets/bench/bench.json on 1747x1742x221, 160^3 and "
                  "512x512x192 specimens, 640x480, step 1, with each mode's ratio to the first");
  bench->add_flag("--table-small", bench_table_small, "The table without the 2.7 GB tomogram");
  bench->add_flag("--readers", bench_readers,
                  "Time opening a 512x512x192 float32 file (NRRD, MRC, NIfTI, raw) against reading its bytes; the "
                  "files go to the --out folder");

  ui::ViewOptions vo;
  tool::RenderOptions view_ro;
  auto* view = app.add_subcommand("view", "The interactive viewer (a window; under Xvfb in tests)");
  view->add_option("scene", view_ro.scene_file, "Scene file (JSON); default: the bundled cell specimen");
  view->add_option("--volume", view_ro.volume_file, "Volume file, overriding the scene's");
  view->add_option("--channel", view_ro.channel, "A multi-channel image's channel to read: an index from 0, or R, G, B");
  view->add_option("--time", view_ro.time, "An OME-Zarr store's time point (as for render)")->check(CLI::NonNegativeNumber);
  view->add_option("--storage", view_ro.storage, "Device storage of float data: auto, r16 or float (as for render)");
  view->add_option("--host-memory", view_ro.host_memory_mb,
                   "Host memory the volume may take, MB (as for render): larger files are mapped or decoded once into "
                   "the decode cache")
      ->check(CLI::PositiveNumber);
  view->add_option("--device-mb", view_ro.device_mb,
                   "Device memory the volume's bricks may hold at once, MB (as for render); a larger volume streams");
  view->add_option("--script", vo.script, "Run the commands of FILE, one a frame (see ui/viewer/script.hpp)");
  view->add_option("--screenshot", vo.screenshot, "With --frames: write the last frame here (PNG and EXR) and exit");
  view->add_option("--frames", vo.frames, "Exit after N frames (0: when the window closes)");
  view->add_option("--preview-level", vo.preview_level,
                   "Show a large volume first at this level of its pyramid while the full resolution loads behind it "
                   "(-1, the default: the finest level of at most 64 MB when the volume takes more than 256 MB; 0: never)")
      ->check(CLI::Range(-1, 30));
  view->add_option("--window", vo.width, "Window width in pixels (default 1024; height 720)");
  view->add_option("--shader-dir", vo.shader_dir,
                   "Hot reload: .comp/.glsl files here override the modes' shader sources and includes; an edit "
                   "recompiles, a compile error is shown in the panel");

  std::string info_file;
  bool info_json = false;
  auto* info = app.add_subcommand("info", "Dimensions, spacing, type and statistics of a volume file");
  info->add_option("file", info_file, "Volume file")->required();
  info->add_flag("--json", info_json, "Print JSON");
  std::string info_channel;
  info->add_option("--channel", info_channel, "A multi-channel image's channel to read: an index from 0, or R, G, B");

  bool cache_clear = false;
  auto* cache = app.add_subcommand("cache",
                                   "The decode cache ($XDG_CACHE_HOME/interfero): the files large volumes were decoded "
                                   "into and their pyramid levels, with their sizes; it is never trimmed by itself");
  bool cache_verify = false;
  cache->add_flag("--clear", cache_clear,
                  "Remove them (Interfero's own files there only; never a temporary a running process is writing)");
  cache->add_flag("--verify", cache_verify,
                  "Check every byte of every decoded file against its checksums (an open checks 16 blocks of 256 KiB); "
                  "remove what does not match");
  std::string phantom_name, phantom_out;
  int64_t phantom_size = 160;
  auto* phantom = app.add_subcommand("phantom", "Write a bundled synthetic specimen as NRRD (.nrrd, or .nrrd.gz)");
  phantom->add_option("name", phantom_name, "cell, blobs or ramp")->required();
  phantom->add_option("--out", phantom_out, "Output file")->required();
  phantom->add_option("--size", phantom_size, "Voxels per axis (default 160)");

  std::string compare_a, compare_b;
  double compare_tolerance = 0;
  auto* compare = app.add_subcommand("compare",
                                     "Compare two EXR images, or two folders of them, channel by channel by value; exit 1 "
                                     "when any differs");
  compare->add_option("a", compare_a, "Image or folder")->required();
  compare->add_option("b", compare_b, "Image or folder")->required();
  compare->add_option("--tolerance", compare_tolerance, "Largest |difference| counted as equal (default 0: every bit)")
      ->check(CLI::Range(0.0, 1e30));

  std::string demo_out = "out/demo";
  auto* demo = app.add_subcommand("demo", "Render every mode of the default scene into out/demo with a timing table");
  add_render_options(demo, ro, false);
  demo->add_option("--out", demo_out, "Output folder (default out/demo)");

  // Name an unknown command plainly (CLI11 would only say that a subcommand is required).
  if (argc > 1 && argv[1][0] != '-') {
    const std::string first = argv[1];
    bool known = false;
    for (const auto* sub : app.get_subcommands({})) known = known || sub->get_name() == first;
    if (!known) {
      std::fprintf(stderr, "error: unknown command '%s' (commands: render, view, bench, info, phantom, demo)\n", first.c_str());
      return 1;
    }
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  }

  auto logger = spdlog::stderr_color_mt("interfero");
  spdlog::set_default_logger(logger);
  spdlog::set_pattern("%^%l%$: %v");
  spdlog::set_level(spdlog::level::from_str(g.log_level));

  if (world) {
    const Collective& procs = world->processes();
    const bool splits =
        *render || (*bench && !bench_table && !bench_table_small && !bench_readers && !bench_levels && sweep.empty());
    if (!splits) {
      if (procs.rank() == 0) report(input_error("under mpirun only render and bench run (split over the processes)"));
      return 1;
    }
    ro.processes = &procs;
    // One voice: rank 0 logs; every process's error reaches it (Collective::agree).
    if (procs.rank() != 0) spdlog::set_level(spdlog::level::off);
    Status st = Ok{};
    try {
      st = *render ? tool::cmd_render(g, ro, out_dir, opd_map, turntable, movie, movie_options)
                   : tool::cmd_bench_split(g, ro, bo);
    } catch (const Failure& f) {
      st = f.error();
    }
    st = procs.agree(st);
    if (!st) return procs.rank() == 0 ? report(st.error()) : (st.error().kind == ErrorKind::Input ? 1 : 2);
    return 0;
  }

  try {
    Status st = Ok{};
    if (*render) st = tool::cmd_render(g, ro, out_dir, opd_map, turntable, movie, movie_options);
    else if (*view) st = ui::cmd_view(g, view_ro, vo);
    else if (*bench && (bench_table || bench_table_small))
      st = tool::cmd_bench_table(g, bo, bench_out, bench_table_small);
    else if (*bench && bench_readers) st = tool::cmd_bench_readers(bench_out, std::max(bo.frames / 4, 3), bo.json);
    else if (*bench && !sweep.empty()) st = tool::cmd_sweep(g, ro, bo, bench_out);
    else if (*bench && bench_levels) st = tool::cmd_bench_levels(g, ro, bo);
    else if (*bench) st = tool::cmd_bench(g, ro, bo);
    else if (*info) st = tool::cmd_info(info_file, info_json, info_channel);
    else if (*phantom) st = tool::cmd_phantom(phantom_name, phantom_size, phantom_out);
    else if (*cache) st = tool::cmd_cache(cache_clear, cache_verify);
    else if (*demo) st = tool::cmd_demo(g, ro, demo_out);
    else if (*compare) st = tool::cmd_compare(compare_a, compare_b, compare_tolerance);
    if (!st) return report(st.error());
  } catch (const Failure& f) {
    return report(f.error());
  } catch (const std::bad_alloc&) {
    return report(internal_error("out of host memory"));
  } catch (const std::exception& e) {
    return report(internal_error(e.what()));
  }
  return 0;
}
