#pragma once
#include <interfero/io/movie.hpp>
#include <interfero/app/outputs.hpp>
#include <interfero/app/session.hpp>

namespace interfero::tool {

// The session (scene, device, modes, renderer) and its helpers are the application's (app/).
using namespace interfero::app;

struct BenchOptions {
  int frames = 20;
  int warmup = 3;
  bool json = false;
};

struct BenchResult {
  std::string mode;
  double median_ms = 0, p90_ms = 0;
  int frames = 0;
  // The last frame's pipeline barriers, and what they were with one after every dispatch (the
  // renderer before its frame graph ordered the passes by their declared reads and writes).
  uint64_t barriers = 0, barriers_one_per_dispatch = 0;
};

// The same rays and samples with nothing but the volume reads: lavapipe's (or the GPU's) ceiling.
struct Ceiling {
  BenchResult timing;
  double samples_per_frame = 0;
  double msamples_per_s() const { return timing.median_ms > 0 ? samples_per_frame / timing.median_ms / 1e3 : 0; }
};
Result<Ceiling> run_ceiling(Session& s, const BenchOptions& b);
// Times the modes already added to the session's renderer, as `bench` does.
Result<BenchResult> run_bench_current(Session& s, const BenchOptions& b, const std::string& label);
Status cmd_sweep(const GlobalOptions& g, const RenderOptions& r, const BenchOptions& b, const std::string& out_dir);

// `movie`: with a turntable, also FILE.mp4 of its frames (io/movie.hpp).
Status cmd_render(const GlobalOptions& g, const RenderOptions& r, const std::string& out_dir, bool opd_map,
                  int turntable = 0, const std::string& movie = "", const io::MovieOptions& movie_options = {});
// `channel`: --channel (a channel of a multi-channel image: an index, or R, G, B).
Status cmd_info(const std::string& file, bool json, const std::string& channel = "");
// `interfero cache [--clear | --verify]`: what the decode cache holds, empty it, or check it
// (cache_command.cpp).
Status cmd_cache(bool clear, bool verify);
// `interfero compare A B [--tolerance T]`: EXR images (or folders of them) by value (compare_command.cpp).
Status cmd_compare(const std::string& a, const std::string& b, double tolerance);
Status cmd_phantom(const std::string& name, int64_t size, const std::string& out);
Result<std::vector<BenchResult>> run_bench(Session& s, const BenchOptions& b);
Status cmd_bench(const GlobalOptions& g, const RenderOptions& r, const BenchOptions& b);
// `bench` under mpirun: the scene's frame split over the processes (bench_split.cpp).
Status cmd_bench_split(const GlobalOptions& g, const RenderOptions& r, const BenchOptions& b);
// `bench --levels`: the frame at each level of the volume's pyramid and its OPD error (bench_levels.cpp).
Status cmd_bench_levels(const GlobalOptions& g, const RenderOptions& r, const BenchOptions& b);
Status cmd_demo(const GlobalOptions& g, const RenderOptions& r, const std::string& out_dir);

}  // namespace interfero::tool
