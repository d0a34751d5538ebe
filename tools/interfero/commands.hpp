#pragma once
#include "session.hpp"

namespace interfero::tool {

struct BenchOptions {
  int frames = 20;
  int warmup = 3;
  bool json = false;
};

struct BenchResult {
  std::string mode;
  double median_ms = 0, p90_ms = 0;
  int frames = 0;
};

Status cmd_render(const GlobalOptions& g, const RenderOptions& r, const std::string& out_dir);
Status cmd_info(const std::string& file, bool json);
Status cmd_phantom(const std::string& name, int64_t size, const std::string& out);
Result<std::vector<BenchResult>> run_bench(Session& s, const BenchOptions& b);
Status cmd_bench(const GlobalOptions& g, const RenderOptions& r, const BenchOptions& b);
Status cmd_demo(const GlobalOptions& g, const RenderOptions& r, const std::string& out_dir);

}  // namespace interfero::tool
