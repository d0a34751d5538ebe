#include <interfero/core/paths.hpp>

#include <cstdlib>

namespace interfero {

std::filesystem::path executable_dir() {
  std::error_code ec;
  auto exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  return ec ? std::filesystem::current_path() : exe.parent_path();
}

std::filesystem::path shader_dir() {
  if (const char* env = std::getenv("INTERFERO_SHADER_DIR"); env && *env) return env;
  return executable_dir() / "shaders";
}

}  // namespace interfero
