// A shader error names the file and the line.
#include "test_support.hpp"

#include <interfero/core/paths.hpp>
#include <interfero/gpu/shader_compiler.hpp>

using namespace interfero;

TEST_CASE("shader compile errors name the file and line", "[gpu][shader]") {
  gpu::ShaderCompiler c({shader_dir()});
  const std::string src = "#version 450\nlayout(local_size_x = 1) in;\nvoid main() {\n  float x = undefined_thing;\n}\n";
  auto r = c.compile_compute({"broken.comp", src}, {});
  REQUIRE_FALSE(r.ok());
  CHECK_THAT(r.error().message, Catch::Contains("broken.comp:4"));
  CHECK_THAT(r.error().message, Catch::Contains("undefined_thing"));
}

TEST_CASE("the engine's ray-cast shader compiles in every variant", "[gpu][shader]") {
  gpu::ShaderCompiler c({shader_dir()});
  for (const char* seg : {"0", "1", "5", "31"})
    for (bool ref : {false, true}) {
      std::map<std::string, std::string> d = {{"CH_DVR_COLOR", "1"}, {"CH_OPD", "1"}, {"TF_SEGMENTS", seg}};
      if (ref) d["STEP_IS_REF"] = "1";
      auto r = c.compile_compute_file(shader_dir() / "raycast.comp", d);
      INFO("TF_SEGMENTS " << seg << (r.ok() ? "" : ": " + r.error().message));
      CHECK(r.ok());
    }
}
