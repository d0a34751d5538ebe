#include <interfero/gpu/shader_compiler.hpp>

#include <glslang/Public/ResourceLimits.h>
#include <glslang/Public/ShaderLang.h>
#include <glslang/SPIRV/GlslangToSpv.h>

#include <fstream>
#include <mutex>
#include <sstream>

namespace interfero::gpu {

namespace {

std::once_flag g_init_once;

struct ProcessInit {
  ProcessInit() { glslang::InitializeProcess(); }
  ~ProcessInit() { glslang::FinalizeProcess(); }
};

void ensure_initialised() {
  static ProcessInit* init = nullptr;
  std::call_once(g_init_once, [] { init = new ProcessInit(); });  // lives for the process
  (void)init;
}

bool read_text(const std::filesystem::path& p, std::string& out) {
  std::ifstream f(p, std::ios::binary);
  if (!f) return false;
  std::ostringstream ss;
  ss << f.rdbuf();
  out = ss.str();
  return true;
}

class Includer : public glslang::TShader::Includer {
 public:
  explicit Includer(const std::vector<std::filesystem::path>& dirs) : dirs_(dirs) {}

  IncludeResult* includeLocal(const char* header, const char* includer, size_t depth) override {
    std::filesystem::path base = std::filesystem::path(includer ? includer : "").parent_path();
    if (auto* r = try_open(base / header)) return r;
    return includeSystem(header, includer, depth);
  }
  IncludeResult* includeSystem(const char* header, const char*, size_t) override {
    for (const auto& d : dirs_)
      if (auto* r = try_open(d / header)) return r;
    return nullptr;
  }
  void releaseInclude(IncludeResult* r) override {
    if (!r) return;
    delete static_cast<std::string*>(r->userData);
    delete r;
  }

 private:
  IncludeResult* try_open(const std::filesystem::path& p) {
    auto* text = new std::string();
    if (!read_text(p, *text)) {
      delete text;
      return nullptr;
    }
    return new IncludeResult(p.string(), text->data(), text->size(), text);
  }
  const std::vector<std::filesystem::path>& dirs_;
};

// glslang writes "ERROR: name:line: message"; keep the lines that say where, drop its summary lines.
std::string tidy_log(const std::string& log) {
  std::istringstream in(log);
  std::string line, out;
  while (std::getline(in, line)) {
    if (line.empty() || line.find("compilation terminated") != std::string::npos ||
        line.find("compilation errors") != std::string::npos)
      continue;
    if (line.rfind("ERROR: ", 0) == 0) line = line.substr(7);
    if (!out.empty()) out += "; ";
    out += line;
  }
  return out.empty() ? log : out;
}

}  // namespace

ShaderCompiler::ShaderCompiler(std::vector<std::filesystem::path> include_dirs)
    : include_dirs_(std::move(include_dirs)) {
  ensure_initialised();
}

ShaderCompiler::~ShaderCompiler() = default;

Result<std::vector<uint32_t>> ShaderCompiler::compile_compute(const ShaderSource& source,
                                                              const std::map<std::string, std::string>& defines) const {
  std::string preamble;
  for (const auto& [k, v] : defines) preamble += "#define " + k + " " + v + "\n";

  glslang::TShader shader(EShLangCompute);
  const char* strings[] = {source.text.c_str()};
  const int lengths[] = {static_cast<int>(source.text.size())};
  const char* names[] = {source.name.c_str()};
  shader.setStringsWithLengthsAndNames(strings, lengths, names, 1);
  shader.setPreamble(preamble.c_str());
  shader.setEnvInput(glslang::EShSourceGlsl, EShLangCompute, glslang::EShClientVulkan, 100);
  shader.setEnvClient(glslang::EShClientVulkan, glslang::EShTargetVulkan_1_2);
  shader.setEnvTarget(glslang::EShTargetSpv, glslang::EShTargetSpv_1_5);
  Includer includer(include_dirs_);
  const auto messages = static_cast<EShMessages>(EShMsgSpvRules | EShMsgVulkanRules);
  if (!shader.parse(GetDefaultResources(), 450, false, messages, includer))
    return internal_error(fmt::format("shader {} does not compile: {}", source.name, tidy_log(shader.getInfoLog())));
  glslang::TProgram program;
  program.addShader(&shader);
  if (!program.link(messages))
    return internal_error(fmt::format("shader {} does not link: {}", source.name, tidy_log(program.getInfoLog())));
  std::vector<uint32_t> spirv;
  glslang::SpvOptions opts;
  opts.disableOptimizer = false;
  opts.optimizeSize = false;
  glslang::GlslangToSpv(*program.getIntermediate(EShLangCompute), spirv, &opts);
  return spirv;
}

Result<std::vector<uint32_t>> ShaderCompiler::compile_compute_file(
    const std::filesystem::path& file, const std::map<std::string, std::string>& defines) const {
  std::string text;
  if (!read_text(file, text)) return internal_error(fmt::format("cannot read shader {}", file.string()));
  return compile_compute({file.string(), std::move(text)}, defines);
}

}  // namespace interfero::gpu
