#pragma once
// GLSL -> SPIR-V with glslang, in process. `#include "x.glsl"` resolves against the including
// file's folder and then the search paths; a compile error names the file and line.

#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include <interfero/core/error.hpp>

namespace interfero::gpu {

struct ShaderSource {
  std::string name;  // shown in error messages: a path or "<mode>:<pass>"
  std::string text;
};

class ShaderCompiler {
 public:
  explicit ShaderCompiler(std::vector<std::filesystem::path> include_dirs);
  ~ShaderCompiler();

  // Compiles a compute shader. `defines` become `#define KEY VALUE` lines after #version.
  Result<std::vector<uint32_t>> compile_compute(const ShaderSource& source,
                                                const std::map<std::string, std::string>& defines) const;
  Result<std::vector<uint32_t>> compile_compute_file(const std::filesystem::path& file,
                                                     const std::map<std::string, std::string>& defines) const;
  const std::vector<std::filesystem::path>& include_dirs() const { return include_dirs_; }

 private:
  std::vector<std::filesystem::path> include_dirs_;
};

}  // namespace interfero::gpu
