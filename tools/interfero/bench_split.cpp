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
  std::vector<double> ms, bytes, cast, wait, exchange, reduce, cast_cpu, reduce_cpu;
  for (int i = 0; i < b.warmup + b.frames; ++i) {
    s.set_azimuth_offset(double(i));  // nothing cached is reused
    const uint64_t sent0 = s.renderer->counters().bytes_sent;
    const auto split0 = s.renderer->counters().split;
    const auto t0 = std::chrono::steady_clock::now();
    auto frame = s.renderer->render(s.frame, written_outputs(s));
    const auto t1 = std::chrono::steady_clock::now();
    IFO_TRY_STATUS(procs.agree_on(frame));
    uint64_t sent[1] = {s.renderer->counters().bytes_sent - sent0};
    procs.sum(std::span<uint64_t>(sent));
    if (i >= b.warmup) {
      ms.push_back(std::chrono::duration<double, std::milli>(t1 - t0).count());
      bytes.push_back(double(sent[0]));
      const auto split1 = s.renderer->counters().split;
      cast.push_back(split1.cast - split0.cast);
      wait.push_back(split1.wait - split0.wait);
      cast_cpu.push_back(split1.cast_cpu - split0.cast_cpu);
      reduce_cpu.push_back(split1.reduce_cpu - split0.reduce_cpu);
      exchange.push_back(split1.exchange - split0.exchange);
      reduce.push_back(split1.reduce - split0.reduce);
    }
  }
  // Each rank's own median, so the slowest slab shows.
  constexpr size_t kPerRank = 7;
  std::vector<double> mine = {median(ms),       median(cast),   median(wait),      median(exchange),
                              median(reduce), median(cast_cpu), median(reduce_cpu)};
  const std::vector<double> per_rank = procs.gather(mine);
  if (procs.rank() == 0) {
    const auto* plan = s.renderer->device_plan();
    nlohmann::json j;
    j["processes"] = procs.size();
    j["median_ms"] = median(ms);
    // Per rank: the frame, its own bricks' cast, waiting for the slowest, the states' trip to the
    // host and back, the reduction.
    for (size_t k = 0; k + kPerRank <= per_rank.size(); k += kPerRank)
      j["ranks"].push_back({{"frame_ms", per_rank[k]}, {"cast_ms", per_rank[k + 1]}, {"wait_ms", per_rank[k + 2]},
                            {"exchange_ms", per_rank[k + 3]}, {"reduce_ms", per_rank[k + 4]},
                            {"cast_cpu_ms", per_rank[k + 5]}, {"reduce_cpu_ms", per_rank[k + 6]}});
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
      std::printf("%-5s %10s %10s %10s %12s %10s %13s %15s\n", "rank", "frame ms", "cast ms", "wait ms", "exchange ms",
                  "reduce ms", "cast cpu ms", "reduce cpu ms");
      for (size_t k = 0; k + kPerRank <= per_rank.size(); k += kPerRank)
        std::printf("%-5zu %10.2f %10.2f %10.2f %12.2f %10.2f %13.2f %15.2f\n", k / kPerRank, per_rank[k], per_rank[k + 1],
                    per_rank[k + 2], per_rank[k + 3], per_rank[k + 4], per_rank[k + 5], per_rank[k + 6]);
    }
  }
  return check_validation(s);
}

}  // namespace interfero::tool
