// `mpirun -np N interfero bench ...`: the frame of every mode of the scene together (as `render`
// makes it), timed on rank 0 (whose frame ends when the reduced states have arrived), with the
// bytes the processes sent per frame and each part of rank 0's frame.
#include "commands.hpp"

#include <nlohmann/json.hpp>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <cstdio>

namespace interfero::tool {

namespace {
double median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}
}  // namespace

Status cmd_bench_split(const GlobalOptions& g, const RenderOptions& r, const BenchOptions& b) {
  if (b.frames < 1 || b.frames > 100000) return input_error("--frames must be 1 to 100000");
  const Collective& procs = r.processes ? *r.processes : Collective::single();
  IFO_TRY(s, open_session(g, r));
  std::vector<double> ms, bytes;
  for (int i = 0; i < b.warmup + b.frames; ++i) {
    s.set_azimuth_offset(double(i));  // nothing cached is reused
    const uint64_t sent0 = s.renderer->bytes_sent();
    const auto t0 = std::chrono::steady_clock::now();
    auto frame = s.renderer->render(s.frame, written_outputs(s));
    const auto t1 = std::chrono::steady_clock::now();
    IFO_TRY_STATUS(procs.agree(frame ? Status(Ok{}) : Status(frame.error())));
    uint64_t sent[1] = {s.renderer->bytes_sent() - sent0};
    procs.sum(std::span<uint64_t>(sent));
    if (i >= b.warmup) {
      ms.push_back(std::chrono::duration<double, std::milli>(t1 - t0).count());
      bytes.push_back(double(sent[0]));
    }
  }
  // Each rank's own median, so the slowest slab shows.
  std::vector<double> mine = {median(ms)};
  const std::vector<double> per_rank = procs.gather(mine);
  if (procs.rank() == 0) {
    const auto* plan = s.renderer->device_plan();
    nlohmann::json j;
    j["processes"] = procs.size();
    j["median_ms"] = median(ms);
    j["rank_median_ms"] = per_rank;
    j["bytes_sent_per_frame"] = median(bytes);
    j["bricks"] = plan ? plan->layout.pieces() : 0;
    j["size"] = {s.frame.width, s.frame.height};
    j["volume"] = s.volume_label;
    j["modes"] = nlohmann::json::array();
    for (const auto& m : s.scene.modes) j["modes"].push_back(m.name);
    j["device"] = s.ctx->device_name();
    if (b.json) {
      std::printf("%s\n", j.dump(2).c_str());
    } else {
      std::printf("%d processes, %dx%d, %s, %zu bricks, %d frames after %d warm-up, device %s\n", procs.size(),
                  s.frame.width, s.frame.height, s.volume_label.c_str(), plan ? plan->layout.pieces() : size_t(0),
                  b.frames, b.warmup, s.ctx->device_name().c_str());
      std::printf("frame median %.2f ms (rank 0); %.3g MB sent per frame by all ranks\n", median(ms), median(bytes) / 1e6);
    }
  }
  return check_validation(s);
}

}  // namespace interfero::tool
