#define CATCH_CONFIG_RUNNER
#include "test_support.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <vector>
#include <memory>

namespace interfero::test {

gpu::Context& gpu_context() {
  static std::unique_ptr<gpu::Context> ctx = [] {
    const char* dev = std::getenv("INTERFERO_TEST_DEVICE");
    auto r = gpu::Context::create({true, dev ? dev : ""});
    if (!r) {
      std::fprintf(stderr, "cannot create the test Vulkan context: %s\n", r.error().message.c_str());
      std::exit(2);
    }
    return std::move(r).value();
  }();
  return *ctx;
}

void write_ball_nrrd(const std::filesystem::path& file, int n) {
  std::vector<float> v(size_t(n) * size_t(n) * size_t(n));
  const double c = 0.5 * n, r = n / 3.0;
  for (int z = 0; z < n; ++z)
    for (int y = 0; y < n; ++y)
      for (int x = 0; x < n; ++x) {
        const double d = std::sqrt((x - c) * (x - c) + (y - c) * (y - c) + (z - c) * (z - c));
        v[(size_t(z) * size_t(n) + size_t(y)) * size_t(n) + size_t(x)] = float(std::clamp((r - d) / 2.0, 0.0, 1.0));
      }
  std::ofstream f(file, std::ios::binary);
  f << "NRRD0004\ntype: float\ndimension: 3\nsizes: " << n << " " << n << " " << n << "\nendian: little\nencoding: raw\n\n";
  f.write(reinterpret_cast<const char*>(v.data()), std::streamsize(v.size() * sizeof(float)));
}

std::filesystem::path scratch_dir(const std::string& name) {
  auto p = std::filesystem::path(INTERFERO_TEST_SCRATCH) / name;
  std::filesystem::remove_all(p);
  std::filesystem::create_directories(p);
  return p;
}

std::filesystem::path source_dir() { return INTERFERO_SOURCE_DIR; }

std::string slurp(const std::filesystem::path& file) {
  std::ifstream f(file);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

}  // namespace interfero::test

int main(int argc, char** argv) {
  if (!std::getenv("XDG_RUNTIME_DIR")) setenv("XDG_RUNTIME_DIR", "/tmp", 0);
  spdlog::set_level(spdlog::level::warn);
  return Catch::Session().run(argc, argv);
}
