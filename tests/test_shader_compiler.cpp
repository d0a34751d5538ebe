// A shader error names the file and the line.
#include "test_support.hpp"

#include <interfero/core/paths.hpp>
#include <interfero/gpu/shader_compiler.hpp>
#include <interfero/render/channel_program.hpp>

using namespace interfero;

TEST_CASE("shader compile errors name the file and line", "[gpu][shader]") {
  gpu::ShaderCompiler c({shader_dir()});
  const std::string src = "#version 450\nlayout(local_size_x = 1) in;\nvoid main() {\n  float x = undefined_thing;\n}\n";
  auto r = c.compile_compute({"broken.comp", src}, {});
  REQUIRE_FALSE(r.ok());
  CHECK_THAT(r.error().message, Catch::Contains("broken.comp:4"));
  CHECK_THAT(r.error().message, Catch::Contains("undefined_thing"));
}

TEST_CASE("the fused ray loop compiles for every combine, with and without the twin, in every variant", "[gpu][shader]") {
  gpu::ShaderCompiler c({shader_dir()});
  auto pl = [](const char* id, uint32_t flags) {
    render::ChannelSpec s;
    s.identity = id;
    s.integrand = IFO_INTEGRAND_PIECEWISE_LINEAR;
    s.map = {{0, 0}, {0.5f, 0.2f}, {1, 1}};
    s.empty_map = s.map;
    s.flags = flags;
    return s;
  };
  auto glsl = [](const char* id, uint32_t combine, uint32_t state) {
    render::ChannelSpec s;
    s.identity = id;
    s.combine = combine;
    s.state_size = state;
    s.format = state == 1 ? IFO_FORMAT_R32F : IFO_FORMAT_RGBA32F;
    s.source = "void IFO_CH(init)() {}\nvec4 IFO_CH(sample)(float v, vec3 p, float L, const bool full) { return vec4(v * L); }\n"
               "vec4 IFO_CH(store)(vec4 s) { return s; }\n";
    return s;
  };
  const std::vector<std::vector<render::ChannelSpec>> sets = {
      {glsl("over", IFO_COMBINE_OVER, 4)},
      {pl("opd", 0), glsl("over", IFO_COMBINE_OVER, 4)},
      {pl("dopd", IFO_CHANNEL_TWIN), glsl("over", IFO_COMBINE_OVER, 4)},
      {glsl("max", IFO_COMBINE_MAX, 1), glsl("min", IFO_COMBINE_MIN, 2), glsl("sum", IFO_COMBINE_SUM, 3)}};
  for (size_t k = 0; k < sets.size(); ++k)
    for (int variant = 0; variant < 8; ++variant) {
      render::RayCastVariant v;
      v.step_is_ref = variant & 1;
      v.slab = variant & 2;
      v.skip = variant & 4;
      v.brick_axis = variant == 7 ? 2 : -1;
      v.bare = variant == 6;
      const auto prog = render::channel_program(sets[k]);
      auto r = c.compile_compute({"ray cast", render::ray_cast_source(prog, sets[k].size(), v)}, {});
      INFO("set " << k << " variant " << variant << (r.ok() ? "" : ": " + r.error().message));
      CHECK(r.ok());
    }
}
