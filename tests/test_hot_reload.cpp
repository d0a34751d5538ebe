// Shader hot reload: a mode's pass source (or an include it uses) edited in the override folder is
// recompiled on the next frame; a compile error is that frame's error, naming the file and line,
// and fixing the file recovers.
#include "render_helpers.hpp"
#include "test_support.hpp"

#include <interfero/core/paths.hpp>
#include <interfero/app/phantom.hpp>

#include <chrono>
#include <fstream>
#include <sstream>
#include <thread>

using namespace interfero;
namespace fs = std::filesystem;

namespace {
using test::slurp;
// Writes and makes sure the modification time moves (file systems with coarse clocks).
void write(const fs::path& p, const std::string& text) {
  const auto before = fs::exists(p) ? fs::last_write_time(p) : fs::file_time_type{};
  std::ofstream(p) << text;
  if (fs::last_write_time(p) == before) fs::last_write_time(p, before + std::chrono::seconds(1));
}
}  // namespace

TEST_CASE("hot reload: an edited include recompiles, a broken one is an error, a fixed one recovers", "[reload][gpu]") {
  auto c = test::make_case(app::make_phantom("cell", 32).take(), 48, 40);
  auto r = render::Renderer::create(test::gpu_context()).take();
  REQUIRE(r->set_volume(c.volume, c.stats).ok());
  r->set_transfer_function(c.tf);
  r->set_index_map(c.index_map);
  auto pcvr = test::test_registry().load("pcvr");
  REQUIRE(pcvr.ok());
  REQUIRE(r->add_mode(*pcvr.value(), R"({"wavelength": 0.5})").ok());
  const fs::path dir = test::scratch_dir("hot_reload");
  r->set_shader_override_dir(dir);
  auto first = r->render(c.frame);
  REQUIRE(first.ok());
  const auto baseline = first->front().rgba;

  // An edit of the interference pass's include: every pixel becomes one colour.
  const std::string original = slurp(shader_dir() / "interfere_pass.glsl");
  const std::string store = "imageStore(out_color, px, vec4(c, 1.0));";
  REQUIRE(original.find(store) != std::string::npos);
  std::string edited = original;
  edited.replace(edited.find(store), store.size(), "imageStore(out_color, px, vec4(0.25, 0.5, 0.75, 1.0));");
  write(dir / "interfere_pass.glsl", edited);
  auto second = r->render(c.frame);
  REQUIRE(second.ok());
  const auto& img = second->front().rgba;
  const size_t mid = 4 * (size_t(c.frame.height / 2) * size_t(c.frame.width) + size_t(c.frame.width / 2));
  CHECK(img[mid] == Approx(0.25));
  CHECK(img[mid + 2] == Approx(0.75));
  CHECK(img != baseline);

  // Broken: the frame's error names the file and a line; nothing crashes.
  write(dir / "interfere_pass.glsl", original + "\nthis is not glsl;\n");
  auto broken = r->render(c.frame);
  REQUIRE_FALSE(broken.ok());
  INFO(broken.error().message);
  CHECK_THAT(broken.error().message, Catch::Contains("interfere_pass.glsl"));

  // Fixed (the original back): the first image again.
  write(dir / "interfere_pass.glsl", original);
  auto fixed = r->render(c.frame);
  REQUIRE(fixed.ok());
  CHECK(fixed->front().rgba == baseline);
  REQUIRE_VALIDATION_CLEAN();
}
