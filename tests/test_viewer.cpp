// The viewer under Xvfb: a scripted session switches the mode, adds and moves a lens, moves the
// slicer's slab and saves the scene; the screenshots change where (and only where) they should.
#include "test_support.hpp"

#include <interfero/io/image_io.hpp>

#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <sys/wait.h>

namespace fs = std::filesystem;
using namespace interfero;

namespace {

int run_viewer(const std::string& args, const fs::path& dir) {
  const std::string cmd = "xvfb-run -a -s '-screen 0 1280x800x24' " + std::string(INTERFERO_BIN) +
                          " --validate view --window 640 " + args + " >" + (dir / "log").string() + " 2>&1";
  const int status = std::system(cmd.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

std::string slurp(const fs::path& p) {
  std::ifstream f(p);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

// Mean |difference| of the RGB bytes (0-255) over the pixels where `inside(x, y)` (normalised
// coordinates) is `want`.
template <class F>
double mean_diff(const io::PngImage& a, const io::PngImage& b, F inside, bool want) {
  REQUIRE(a.width == b.width);
  REQUIRE(a.height == b.height);
  double sum = 0;
  size_t n = 0;
  for (int y = 0; y < a.height; ++y)
    for (int x = 0; x < a.width; ++x) {
      if (inside((x + 0.5) / a.width, (y + 0.5) / a.height) != want) continue;
      const size_t i = 4 * (size_t(y) * size_t(a.width) + size_t(x));
      for (int c = 0; c < 3; ++c) sum += std::abs(int(a.rgba[i + size_t(c)]) - int(b.rgba[i + size_t(c)]));
      n += 3;
    }
  return n ? sum / double(n) : 0;
}

}  // namespace

TEST_CASE("viewer: a scripted session with a lens and the slicer", "[viewer]") {
  const fs::path dir = test::scratch_dir("viewer_script");
  {
    std::ofstream s(dir / "session.txt");
    s << "mode pcvr\nwait 1\nscreenshot " << (dir / "a.png").string() << "\n"
      << "lens add dicvr 0.25 0.5 0.12\nwait 1\nscreenshot " << (dir / "b.png").string() << "\n"
      << "lens move 0 0.75 0.5\nwait 1\nscreenshot " << (dir / "c.png").string() << "\n"
      << "slab 0 30\nwait 1\nscreenshot " << (dir / "d.png").string() << "\n"
      << "save " << (dir / "saved.json").string() << "\nquit\n";
  }
  const int code = run_viewer("--script " + (dir / "session.txt").string(), dir);
  INFO(slurp(dir / "log"));
  REQUIRE(code == 0);
  auto a = io::read_png(dir / "a.png").take(), b = io::read_png(dir / "b.png").take(),
       c = io::read_png(dir / "c.png").take(), d = io::read_png(dir / "d.png").take();
  const double aspect = double(a.width) / a.height;
  // The lens: a circle of radius 0.12 image heights (a margin of 0.02 for the outline and rim).
  auto lens_at = [&](double cx, double cy, double margin) {
    return [=](double x, double y) { return std::hypot((x - cx) * aspect, y - cy) < 0.12 + margin; };
  };
  const double in_b = mean_diff(a, b, lens_at(0.25, 0.5, -0.02), true);
  const double out_b = mean_diff(a, b, lens_at(0.25, 0.5, 0.02), false);
  INFO("adding the lens: mean |diff| " << in_b << " inside it, " << out_b << " outside");
  CHECK(in_b > 2.0);    // DICVR inside the lens differs from PCVR
  CHECK(out_b < 0.05);  // and nothing else moved
  // Moved: the old place shows PCVR again, the new place changed.
  const double old_place = mean_diff(a, c, lens_at(0.25, 0.5, 0.02), true);
  const double new_place = mean_diff(a, c, lens_at(0.75, 0.5, -0.02), true);
  const double elsewhere = mean_diff(a, c, [&](double x, double y) {
    return lens_at(0.25, 0.5, 0.02)(x, y) || lens_at(0.75, 0.5, 0.02)(x, y);
  }, false);
  INFO("moving it: " << old_place << " at the old place, " << new_place << " at the new, " << elsewhere
                     << " elsewhere");
  CHECK(old_place < 0.05);
  CHECK(new_place > 2.0);
  // The slab cuts the specimen: the image outside the lens changes too.
  const double slab = mean_diff(c, d, lens_at(0.75, 0.5, 0.02), false);
  INFO("the slab: " << slab);
  CHECK(slab > 1.0);
  // The saved scene has the lens where it was moved, and the slab.
  const auto saved = nlohmann::json::parse(slurp(dir / "saved.json"));
  REQUIRE(saved["lenses"].size() == 1);
  CHECK(saved["lenses"][0]["circle"][0].get<double>() == Approx(0.75));
  CHECK(saved.contains("slicer"));
}

TEST_CASE("viewer: --screenshot FILE --frames N renders N frames, writes the last and exits", "[viewer]") {
  const fs::path dir = test::scratch_dir("viewer_shot");
  const int code = run_viewer("--frames 3 --screenshot " + (dir / "shot.png").string(), dir);
  INFO(slurp(dir / "log"));
  REQUIRE(code == 0);
  auto img = io::read_png(dir / "shot.png").take();
  CHECK(img.width == 640);
  CHECK(fs::exists(dir / "shot.exr"));
  // Not a blank frame: the specimen is in the middle.
  const size_t mid = 4 * (size_t(img.height / 2) * size_t(img.width) + size_t(img.width / 2));
  const size_t corner = 0;
  CHECK(std::abs(int(img.rgba[mid]) - int(img.rgba[corner])) + std::abs(int(img.rgba[mid + 1]) - int(img.rgba[corner + 1])) > 10);
}

TEST_CASE("viewer: a bad script line is one clear error", "[viewer]") {
  const fs::path dir = test::scratch_dir("viewer_bad");
  { std::ofstream(dir / "bad.txt") << "wait 1\nfrobnicate 3\n"; }
  const int code = run_viewer("--script " + (dir / "bad.txt").string(), dir);
  CHECK(code == 1);
  CHECK_THAT(slurp(dir / "log"), Catch::Contains("cannot run 'frobnicate 3'"));
}

TEST_CASE("viewer: shader hot reload shows a compile error and recovers when the file is fixed", "[viewer][reload]") {
  const fs::path dir = test::scratch_dir("viewer_reload");
  const fs::path shaders = dir / "shaders";
  fs::create_directories(shaders);
  const fs::path good = test::source_dir() / "engine/shaders/interfere_pass.glsl";
  { std::ofstream(dir / "broken.glsl") << slurp(good) << "\nthis is not glsl;\n"; }
  {
    std::ofstream s(dir / "reload.txt");
    s << "mode pcvr\nwait 1\nscreenshot " << (dir / "a.png").string() << "\n"
      << "copy " << (dir / "broken.glsl").string() << " " << (shaders / "interfere_pass.glsl").string() << "\n"
      << "sleep 700\nwait 2\nexpect-error interfere_pass.glsl\n"
      << "copy " << good.string() << " " << (shaders / "interfere_pass.glsl").string() << "\n"
      << "sleep 700\nwait 2\nscreenshot " << (dir / "b.png").string() << "\nquit\n";
  }
  const int code = run_viewer("--shader-dir " + shaders.string() + " --script " + (dir / "reload.txt").string(), dir);
  const std::string log = slurp(dir / "log");
  INFO(log);
  REQUIRE(code == 0);
  CHECK_THAT(log, Catch::Contains("interfere_pass.glsl"));  // the error was reported, the viewer went on
  auto a = io::read_png(dir / "a.png").take(), b = io::read_png(dir / "b.png").take();
  CHECK(a.rgba == b.rgba);  // fixed: the same image as before the edit
}
