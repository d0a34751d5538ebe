#define CATCH_CONFIG_RUNNER
#include "test_support.hpp"

#include <spdlog/spdlog.h>

#include <cstdlib>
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

std::filesystem::path scratch_dir(const std::string& name) {
  auto p = std::filesystem::path(INTERFERO_TEST_SCRATCH) / name;
  std::filesystem::remove_all(p);
  std::filesystem::create_directories(p);
  return p;
}

std::filesystem::path source_dir() { return INTERFERO_SOURCE_DIR; }

}  // namespace interfero::test

int main(int argc, char** argv) {
  if (!std::getenv("XDG_RUNTIME_DIR")) setenv("XDG_RUNTIME_DIR", "/tmp", 0);
  spdlog::set_level(spdlog::level::warn);
  return Catch::Session().run(argc, argv);
}
