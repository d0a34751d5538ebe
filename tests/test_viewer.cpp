// The viewer under Xvfb: a scripted session switches the mode, adds and moves a lens, moves the
// slicer's slab and saves the scene; the screenshots change where (and only where) they should.
#include "movie_check.hpp"
#include "test_support.hpp"

#include <unistd.h>

#include <interfero/core/atomic_file.hpp>
#include <interfero/io/image_io.hpp>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <set>
#include <sstream>
#include <sys/wait.h>

namespace fs = std::filesystem;
using namespace interfero;

namespace {

// xvfb-run -a looks for a free display from 99 up, and two test processes started together can both
// take the same one (one X server then fails to start: the flakes seen under ctest -j). Each run
// starts its search from its own number: the process id and a counter.
std::string xvfb_server_num() {
  static int calls = 0;
  return std::to_string(100 + (int(::getpid()) * 16 + calls++) % 20000);
}

// The X authority file is the test's own (-f): without one, xvfb-run makes a temporary folder and
// exits 5 when it cannot remove it afterwards, which a fresh Debian root showed once — a failure of
// the harness that read as the viewer's exit code. Xvfb's own messages go to xvfb.log.
// `wrap`: a command the binary runs under (a shell setting a limit), its output then through a pipe.
int run_viewer(const std::string& args, const fs::path& dir, const std::string& wrap = "") {
  const std::string cmd = "xvfb-run -a -n " + xvfb_server_num() + " -f " + (dir / "Xauthority").string() + " -e " +
                          (dir / "xvfb.log").string() + " -s '-screen 0 1280x800x24' " + wrap + std::string(INTERFERO_BIN) +
                          " --validate view --window 640 " + args + (wrap.empty() ? " >" : " 2>&1 | cat >") +
                          (dir / "log").string() + " 2>&1";
  if (!wrap.empty()) {
    // (a script run with pipefail: the viewer's exit status, not cat's)
    std::ofstream(dir / "run.sh") << cmd << "\n";
    const int status = std::system(("bash -o pipefail " + (dir / "run.sh").string()).c_str());
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  }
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

// A driver of real X input (tests/viewer_*.sh NAME: the viewer under Xvfb, xdotool's clicks and
// keys) run into the scratch folder NAME; what it printed is NAME.log beside it, the viewer's log
// NAME/log. True when it exited 0.
bool run_driver(const std::string& name, const fs::path& dir) {
  const std::string cmd = (test::source_dir() / ("tests/" + name + ".sh")).string() + " " + INTERFERO_BIN + " " +
                          dir.string() + " >" + (dir.string() + ".log") + " 2>&1";
  const int status = std::system(cmd.c_str());
  return WIFEXITED(status) && WEXITSTATUS(status) == 0;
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
  // The image beside the panel: 640 less the panel's 256 (40 % of a window under 825 pixels).
  CHECK(img.width == 640 - 256);
  CHECK(fs::exists(dir / "shot.exr"));
  // Not a blank frame: the specimen is in the middle.
  const size_t mid = 4 * (size_t(img.height / 2) * size_t(img.width) + size_t(img.width / 2));
  const size_t corner = 0;
  CHECK(std::abs(int(img.rgba[mid]) - int(img.rgba[corner])) + std::abs(int(img.rgba[mid + 1]) - int(img.rgba[corner + 1])) > 10);
}

TEST_CASE("viewer: an edit the modes refuse is shown and undone, and the last good state stays", "[viewer]") {
  const fs::path dir = test::scratch_dir("viewer_edit_refused");
  {
    std::ofstream s(dir / "edit.txt");
    s << "mode pcvr\nedit modulation 0.8\nwait 1\nscreenshot " << (dir / "a.png").string() << "\n"
      << "edit modulation 5\nwait 1\nexpect-error $.modes.pcvr.modulation: must lie in [0, 1]\n"
      << "screenshot " << (dir / "b.png").string() << "\nsave " << (dir / "scene.json").string() << "\nquit\n";
  }
  const int code = run_viewer("--script " + (dir / "edit.txt").string(), dir);
  const std::string log = slurp(dir / "log");
  INFO(log);
  REQUIRE(code == 0);
  CHECK_THAT(log, Catch::Contains("must lie in [0, 1] (the edit is undone)"));
  // The image and the saved scene are the last good state's: modulation 0.8, not 5.
  CHECK(io::read_png(dir / "a.png").take().rgba == io::read_png(dir / "b.png").take().rgba);
  const auto j = nlohmann::json::parse(slurp(dir / "scene.json"));
  bool found = false;
  for (const auto& m : j["modes"].items())
    if (m.key() == "pcvr") found = m.value()["modulation"].get<double>() == 0.8;
  CHECK(found);
}

TEST_CASE("viewer: a bad script line is one clear error", "[viewer]") {
  const fs::path dir = test::scratch_dir("viewer_bad");
  { std::ofstream(dir / "bad.txt") << "wait 1\nfrobnicate 3\n"; }
  const int code = run_viewer("--script " + (dir / "bad.txt").string(), dir);
  CHECK(code == 1);
  CHECK_THAT(slurp(dir / "log"), Catch::Contains("cannot run 'frobnicate 3'"));
  // A view the camera does not know is refused where it is given, as --view is.
  { std::ofstream(dir / "view.txt") << "wait 1\nview sideways\n"; }
  CHECK(run_viewer("--script " + (dir / "view.txt").string(), dir) == 1);
  const std::string log = slurp(dir / "log");
  CHECK_THAT(log, Catch::Contains("view.txt: --view 'sideways': expected one of"));
  CHECK(std::count(log.begin(), log.end(), '\n') >= 1);
}

TEST_CASE("viewer: shader hot reload shows a compile error and recovers when the file is fixed", "[viewer][reload]") {
  const fs::path dir = test::scratch_dir("viewer_reload");
  const fs::path shaders = dir / "shaders";
  fs::create_directories(shaders);
  const fs::path good = test::source_dir() / "modes/optics/shaders/interfere_pass.glsl";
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

namespace {
// Pixels brighter than the background (any channel above 12 of 255).
size_t lit_pixels(const io::PngImage& a) {
  size_t n = 0;
  for (size_t i = 0; i < a.rgba.size(); i += 4)
    if (a.rgba[i] > 12 || a.rgba[i + 1] > 12 || a.rgba[i + 2] > 12) ++n;
  return n;
}
// Mean |difference| (0-255) between b and a shifted right by `shift` pixels, over the columns both cover.
double shifted_diff(const io::PngImage& a, const io::PngImage& b, int shift) {
  double sum = 0;
  size_t n = 0;
  for (int y = 0; y < a.height; ++y)
    for (int x = std::max(0, shift); x < std::min(a.width, a.width + shift); ++x) {
      const size_t ib = 4 * (size_t(y) * size_t(a.width) + size_t(x)), ia = ib - 4 * size_t(shift);
      for (int c = 0; c < 3; ++c) sum += std::abs(int(a.rgba[ia + size_t(c)]) - int(b.rgba[ib + size_t(c)]));
      n += 3;
    }
  return sum / double(n);
}
}  // namespace

TEST_CASE("viewer: pan, zoom and the editors change the image as they should and are saved", "[viewer]") {
  const fs::path dir = test::scratch_dir("viewer_tools");
  auto shot = [&](const char* name) { return "wait 1\nscreenshot " + (dir / name).string() + "\n"; };
  {
    std::ofstream s(dir / "tools.txt");
    // (the panel hidden: the zoom's area is measured on the whole image)
    s << "panel off\northo on\n" << shot("a.png") << "pan 0.125 0\n" << shot("b.png") << "pan -0.125 0\nzoom 1.5\n"
      << shot("c.png") << "zoom 0.6666666666666666\ntf-opacity 4 0\n" << shot("d.png")
      << "mode pcvr\nset wavelength 3.0\n" << shot("e.png") << "index-scale 0.25\n" << shot("f.png")
      << "mode pcvr-mw\n" << shot("g.png") << "wl-point 0.5 0.5\nwl-set 2 0.8\n" << shot("h.png")
      << "mode dvr\nslab 0 40\nslab-plane 1 60\n" << shot("i.png")
      << "save " << (dir / "saved.json").string() << "\nquit\n";
  }
  const int code = run_viewer("--script " + (dir / "tools.txt").string(), dir);
  INFO(slurp(dir / "log"));
  REQUIRE(code == 0);
  auto img = [&](const char* n) { return io::read_png(dir / n).take(); };
  const auto a = img("a.png"), b = img("b.png"), c = img("c.png"), d = img("d.png"), e = img("e.png"),
             f = img("f.png"), g = img("g.png"), h = img("h.png"), i = img("i.png");
  // Orthographic pan by 0.125 image heights: the image moves right by exactly that many pixels.
  const int shift = int(std::lround(0.125 * a.height));
  const double moved = shifted_diff(a, b, shift), unmoved = shifted_diff(a, b, 0);
  INFO("pan: mean |diff| " << moved << " against the image shifted " << shift << " px, " << unmoved << " unshifted");
  CHECK(moved < 0.5);
  CHECK(unmoved > 3.0);
  // Zoom 1.5: the lit area grows by 1.5^2 (the specimen stays inside the frame).
  const double area = double(lit_pixels(c)) / double(lit_pixels(a));
  INFO("zoom 1.5: lit area ratio " << area);
  CHECK(area == Approx(2.25).epsilon(0.08));
  // The transfer function's top point made transparent: the DVR image changes.
  INFO("tf: " << mean_diff(a, d, [](double, double) { return true; }, true));
  CHECK(mean_diff(a, d, [](double, double) { return true; }, true) > 0.5);
  // A quarter of the index contrast at a fixed λ: the phase image changes (with the automatic λ it
  // would not: that λ follows the OPD's range). A new λ point with its own λ changes the image too.
  const auto all = [](double, double) { return true; };
  INFO("index contrast: " << mean_diff(e, f, all, true) << ", new λ point: " << mean_diff(g, h, all, true)
                          << ", slab: " << mean_diff(d, i, all, true));
  CHECK(mean_diff(e, f, all, true) > 1.0);
  CHECK(mean_diff(g, h, all, true) > 1.0);
  // The slab cuts the specimen (DVR, against the same transfer function before it).
  CHECK(mean_diff(d, i, all, true) > 1.0);
  const auto saved = nlohmann::json::parse(slurp(dir / "saved.json"));
  CHECK(saved["camera"].value("zoom", 1.0) == Approx(1.0));
  CHECK(saved["transfer_function"][4]["rgba"][3].get<double>() == 0.0);
  CHECK(saved["index_map"]["points"][1][1].get<double>() == Approx(0.0075));
  CHECK(saved["modes"]["pcvr"]["wavelength"].get<double>() == 3.0);
  REQUIRE(saved["modes"]["pcvr-mw"]["wavelength_points"].size() == 3);
  CHECK(saved["modes"]["pcvr-mw"]["wavelength_points"][2][2].get<double>() == 0.8);
  // The upper plane moved to 60, the lower stayed at -20: centre 20, thickness 80.
  CHECK(saved["slicer"]["center"].get<double>() == Approx(20.0));
  CHECK(saved["slicer"]["thickness"].get<double>() == Approx(80.0));
}

TEST_CASE("viewer: without a scene, the modes carry the bundled default scene's parameters", "[viewer]") {
  const fs::path dir = test::scratch_dir("viewer_defaults");
  { std::ofstream(dir / "s.txt") << "wait 1\nsave " << (dir / "saved.json").string() << "\nquit\n"; }
  REQUIRE(run_viewer("--script " + (dir / "s.txt").string(), dir) == 0);
  const auto saved = nlohmann::json::parse(slurp(dir / "saved.json"));
  const auto bundled = nlohmann::json::parse(slurp(test::source_dir() / "assets/scenes/default.json"));
  CHECK(saved["modes"] == bundled["modes"]);
}

TEST_CASE("viewer: real X input orbits, places a wavelength point (Ctrl+click) and pans (right drag)", "[viewer][input]") {
  const fs::path dir = test::scratch_dir("viewer_tools_input");
  const bool ran = run_driver("viewer_tools_input", dir);
  INFO(slurp(dir.string() + ".log") << slurp(dir / "log"));
  REQUIRE(ran);
  const auto saved = nlohmann::json::parse(slurp(dir / "saved.json"));
  // The drag turned the camera from its 45 degrees.
  CHECK(saved["camera"]["azimuth_deg"].get<double>() != Approx(45.0));
  // The point sits where the click was: (200, 360) in an 800x720 window, whose image is the 480
  // columns left of the panel's 320.
  const auto& pts = saved["modes"]["pcvr-mw"]["wavelength_points"];
  REQUIRE(pts.size() == 3);
  CHECK(pts[2][0].get<double>() == Approx(200.0 / 480.0).margin(0.002));
  CHECK(pts[2][1].get<double>() == Approx(0.5).margin(0.002));
  // 80 pixels to the right in a 720-pixel-high image.
  CHECK(saved["camera"]["pan"][0].get<double>() == Approx(80.0 / 720.0).margin(0.003));
  CHECK(saved["camera"]["pan"][1].get<double>() == Approx(0.0).margin(0.003));
}

TEST_CASE("viewer: a volume file loads behind a progress bar that counts its bytes, and a bad one is one error", "[viewer]") {
  const fs::path dir = test::scratch_dir("viewer_progress");
  // 192^3 float32 (28.3 MB) with a JSON sidecar.
  const int n = 192;
  {
    std::vector<float> v(size_t(n) * n * n);
    for (size_t k = 0; k < v.size(); ++k) v[k] = float(k % 1000) / 1000.0f;
    std::ofstream(dir / "vol.raw", std::ios::binary).write(reinterpret_cast<const char*>(v.data()), std::streamsize(v.size() * 4));
    std::ofstream(dir / "vol.raw.json") << R"({"dims": [192, 192, 192], "type": "float32"})";
  }
  const int code = run_viewer("--log-level debug --volume " + (dir / "vol.raw").string() + " --frames 2", dir);
  const std::string log = slurp(dir / "log");
  INFO(log);
  REQUIRE(code == 0);
  // "loaded FILE in X s (read and checked in Y s, 28.3 MB; N progress frames shown)"
  CHECK_THAT(log, Catch::Contains("28.3 MB;"));
  CHECK_THAT(log, Catch::Contains("progress frames shown"));
  // The upload shows its progress too, a slab of about 16 MiB at a time (once one static frame for
  // all of it): 28.3 MB of R32F texels in two.
  CHECK_THAT(log, Catch::Contains("upload: 16.") && Catch::Contains("upload: 28.3 of 28.3 MB shown"));
  // A damaged file: one error line and exit code 1, no crash, no window left open.
  { std::ofstream(dir / "bad.raw.json") << R"({"dims": [192, 192, 192], "type": "float32"})"; }
  { std::ofstream(dir / "bad.raw", std::ios::binary) << "short"; }
  const int bad = run_viewer("--volume " + (dir / "bad.raw").string() + " --frames 2", dir);
  CHECK(bad == 1);
  CHECK_THAT(slurp(dir / "log"), Catch::Contains("error: "));
}

TEST_CASE("viewer: the image is laid out beside the panel, docked on either side or hidden", "[viewer]") {
  const fs::path dir = test::scratch_dir("viewer_dock");
  {
    std::ofstream s(dir / "dock.txt");
    s << "wait 2\nscreenshot " << (dir / "right_shot.png").string() << "\ngrab " << (dir / "right.png").string()
      << "\nwait 1\ndock left\nwait 2\nscreenshot " << (dir / "left_shot.png").string() << "\ngrab "
      << (dir / "left.png").string() << "\nwait 1\npanel off\nwait 2\nscreenshot " << (dir / "none_shot.png").string()
      << "\ngrab " << (dir / "none.png").string() << "\nresize 400 300\nwait 3\nscreenshot "
      << (dir / "small_shot.png").string() << "\npanel on\nwait 2\nscreenshot " << (dir / "small_panel.png").string()
      << "\nquit\n";
  }
  const int code = run_viewer("--script " + (dir / "dock.txt").string(), dir);
  INFO(slurp(dir / "log"));
  REQUIRE(code == 0);
  const auto png = [&](const char* n) { return io::read_png(dir / n).take(); };
  // The window's pixels at x0.. beside the panel are the screenshot's (the frame is rendered at the
  // area's size and blitted 1:1), above the notices of the files written (the bottom 160 rows:
  // up to six lines of them by the last grab).
  const auto area_matches = [&](const io::PngImage& window, const io::PngImage& shot, int x0) {
    REQUIRE(shot.height == window.height);
    double sum = 0;
    size_t n = 0;
    for (int y = 0; y < window.height - 160; ++y)
      for (int x = 0; x < shot.width; ++x)
        for (int c = 0; c < 3; ++c) {
          sum += std::abs(int(window.rgba[4 * (size_t(y) * size_t(window.width) + size_t(x0 + x)) + size_t(c)]) -
                          int(shot.rgba[4 * (size_t(y) * size_t(shot.width) + size_t(x)) + size_t(c)]));
          ++n;
        }
    return sum / double(n);
  };
  const auto right = png("right.png"), right_shot = png("right_shot.png"), left = png("left.png"),
             left_shot = png("left_shot.png"), none = png("none.png"), none_shot = png("none_shot.png");
  // 640 wide: the panel takes 256 (40 %), the image the other 384; hidden, the image takes all.
  CHECK(right_shot.width == 384);
  CHECK(left_shot.width == 384);
  CHECK(none_shot.width == 640);
  const double r = area_matches(right, right_shot, 0), l = area_matches(left, left_shot, 256),
               h = area_matches(none, none_shot, 0);
  INFO("window against screenshot, mean |diff|: docked right " << r << ", docked left " << l << ", hidden " << h);
  CHECK(r < 0.5);
  CHECK(l < 0.5);
  CHECK(h < 0.5);
  // And the panel is where the image is not: the left-docked window's first 256 columns are no
  // part of the screenshot (placed there, they differ).
  CHECK(area_matches(left, left_shot, 0) > 5.0);
  // A 400x300 window keeps 240 columns for the image beside a 160-pixel panel (it once showed only
  // the panel over the image).
  CHECK(png("small_shot.png").width == 400);
  CHECK(png("small_panel.png").width == 240);
  CHECK(png("small_panel.png").height == 300);
}

TEST_CASE("viewer: a lens's own parameters, and a scene saved and loaded again restores the image", "[viewer]") {
  const fs::path dir = test::scratch_dir("viewer_load");
  {
    std::ofstream s(dir / "load.txt");
    s << "mode dvr\nlens add pcvr 0.5 0.5 0.15\nwait 1\nscreenshot " << (dir / "a.png").string() << "\n"
      << "lens set 0 modulation 0.1\nwait 1\nscreenshot " << (dir / "b.png").string() << "\n"
      << "save " << (dir / "saved.json").string() << "\n"
      << "tf-opacity 4 0\norbit 40 0\nlens remove 0\nwait 1\nscreenshot " << (dir / "c.png").string() << "\n"
      << "load " << (dir / "saved.json").string() << "\nwait 1\nscreenshot " << (dir / "d.png").string() << "\n"
      << "quit\n";
  }
  const int code = run_viewer("--script " + (dir / "load.txt").string(), dir);
  INFO(slurp(dir / "log"));
  REQUIRE(code == 0);
  const auto a = io::read_png(dir / "a.png").take(), b = io::read_png(dir / "b.png").take(),
             c = io::read_png(dir / "c.png").take(), d = io::read_png(dir / "d.png").take();
  const double aspect = double(a.width) / a.height;
  auto in_lens = [&](double margin) {
    return [=](double x, double y) { return std::hypot((x - 0.5) * aspect, y - 0.5) < 0.15 + margin; };
  };
  const double inside = mean_diff(a, b, in_lens(-0.02), true), outside = mean_diff(a, b, in_lens(0.02), false);
  INFO("the lens's modulation: " << inside << " inside, " << outside << " outside");
  CHECK(inside > 2.0);
  CHECK(outside < 0.05);
  const auto all = [](double, double) { return true; };
  INFO("changed: " << mean_diff(b, c, all, true) << ", loaded again: " << mean_diff(b, d, all, true));
  CHECK(mean_diff(b, c, all, true) > 2.0);
  CHECK(mean_diff(b, d, all, true) < 0.05);  // the saved scene, loaded: the same image
  CHECK_THAT(slurp(dir / "log"), Catch::Contains("loaded the scene"));
  // A scene file that does not parse: one error, exit code 1.
  { std::ofstream(dir / "broken.json") << "{\"interfero_scene\": 1, \"colour\": 3}"; }
  { std::ofstream(dir / "bad.txt") << "wait 1\nload " << (dir / "broken.json").string() << "\n"; }
  CHECK(run_viewer("--script " + (dir / "bad.txt").string(), dir) == 1);
  CHECK_THAT(slurp(dir / "log"), Catch::Contains("$.colour: unknown key"));
}

TEST_CASE("viewer: lenses keep their place when the window is resized", "[viewer]") {
  const fs::path dir = test::scratch_dir("viewer_resize");
  {
    std::ofstream s(dir / "resize.txt");
    s << "mode pcvr\nwait 1\nscreenshot " << (dir / "a0.png").string() << "\n"
      << "lens add dicvr 0.5 0.5 0.12\nwait 1\nscreenshot " << (dir / "a1.png").string() << "\n"
      << "resize 900 500\nwait 3\nscreenshot " << (dir / "b1.png").string() << "\n"
      << "lens remove 0\nwait 1\nscreenshot " << (dir / "b0.png").string() << "\nquit\n";
  }
  const int code = run_viewer("--script " + (dir / "resize.txt").string(), dir);
  INFO(slurp(dir / "log"));
  REQUIRE(code == 0);
  const auto a0 = io::read_png(dir / "a0.png").take(), a1 = io::read_png(dir / "a1.png").take(),
             b0 = io::read_png(dir / "b0.png").take(), b1 = io::read_png(dir / "b1.png").take();
  REQUIRE(b1.width == 900 - 330);  // (beside the panel)
  REQUIRE(b1.height == 500);
  // In each size, the lens is where its normalised centre and radius (image heights) say. (It sits
  // on the specimen: in the medium, where the OPD is zero, DICVR and PCVR look the same.)
  for (auto [with, without] : {std::pair{&a1, &a0}, std::pair{&b1, &b0}}) {
    const double aspect = double(with->width) / with->height;
    auto lens = [&](double margin) {
      return [=](double x, double y) { return std::hypot((x - 0.5) * aspect, y - 0.5) < 0.12 + margin; };
    };
    const double inside = mean_diff(*without, *with, lens(-0.02), true);
    const double outside = mean_diff(*without, *with, lens(0.02), false);
    INFO(with->width << "x" << with->height << ": " << inside << " inside the lens, " << outside << " outside");
    CHECK(inside > 2.0);
    CHECK(outside < 0.05);
  }
}

TEST_CASE("viewer: a save that cannot complete leaves the old scene file whole", "[viewer]") {
  const fs::path dir = test::scratch_dir("viewer_save_fails");
  const fs::path scene = dir / "scene.json";
  const std::string old_text = "{\"interfero_scene\": 1}\n";
  { std::ofstream(scene) << old_text; }
  { std::ofstream(dir / "save.txt") << "wait 1\norbit 30 0\nsave " << scene.string() << "\n"; }
  // A file-size limit of 512 bytes (SIGXFSZ ignored: a write past it fails as on a full disk); the
  // log goes through a pipe, which the limit does not touch.
  const int code = run_viewer(scene.string() + " --script " + (dir / "save.txt").string(), dir,
                              "sh -c 'trap \"\" XFSZ; ulimit -f 1; exec \"$0\" \"$@\"' ");
  CHECK(code == 1);
  CHECK_THAT(slurp(dir / "log"), Catch::Contains("cannot be written") && Catch::Contains("File too large"));
  CHECK(slurp(scene) == old_text);
  // No temporary left beside it.
  for (const auto& e : fs::directory_iterator(dir)) CHECK_FALSE(is_temporary_name(e.path().filename().string()));
}

TEST_CASE("viewer: a saved scene names its volume relative to itself and loads from another folder", "[viewer]") {
  const fs::path dir = test::scratch_dir("viewer_save_volume");
  {
    std::vector<float> v(size_t(24) * 20 * 16);
    for (size_t k = 0; k < v.size(); ++k) v[k] = float(k % 97) / 97.0f;
    std::ofstream(dir / "vol.raw", std::ios::binary).write(reinterpret_cast<const char*>(v.data()), std::streamsize(v.size() * 4));
    std::ofstream(dir / "vol.raw.json") << R"({"dims": [24, 20, 16], "type": "float32"})";
  }
  const fs::path saved = dir / "scenes" / "deeper" / "saved.json";
  {
    std::ofstream s(dir / "s.txt");
    s << "wait 1\nscreenshot " << (dir / "a.png").string() << "\nsave " << saved.string() << "\norbit 60 0\nwait 1\n"
      << "load " << saved.string() << "\nwait 1\nscreenshot " << (dir / "b.png").string() << "\nquit\n";
  }
  const int code = run_viewer("--volume " + (dir / "vol.raw").string() + " --script " + (dir / "s.txt").string(), dir);
  INFO(slurp(dir / "log"));
  REQUIRE(code == 0);
  const auto j = nlohmann::json::parse(slurp(saved));
  CHECK(j["volume"]["file"].get<std::string>() == "../../vol.raw");
  // Loaded again (from its own folder's point of view): the same image as when it was saved.
  CHECK(io::read_png(dir / "a.png").take().rgba == io::read_png(dir / "b.png").take().rgba);
}

namespace {
// One "memory LABEL: rss N KiB, device N KiB, graph images N (N KiB), read-back buffers N (N KiB),
// pipelines N, graph records N" line of the viewer's log.
struct MemoryLine {
  uint64_t rss_kib = 0, device_kib = 0, images = 0, image_kib = 0, buffers = 0, buffer_kib = 0, pipelines = 0, records = 0;
};
MemoryLine memory_line(const std::string& log, const std::string& label) {
  const std::string key = "memory " + label + ": ";
  const auto at = log.find(key);
  REQUIRE(at != std::string::npos);
  MemoryLine m;
  const int n = std::sscanf(log.c_str() + at + key.size(),
                            "rss %lu KiB, device %lu KiB, graph images %lu (%lu KiB), read-back buffers %lu (%lu KiB), "
                            "pipelines %lu, graph records %lu",
                            &m.rss_kib, &m.device_kib, &m.images, &m.image_kib, &m.buffers, &m.buffer_kib, &m.pipelines,
                            &m.records);
  REQUIRE(n == 8);
  return m;
}
}  // namespace

TEST_CASE("viewer: 500 lens positions and 50 window sizes leave host and device memory bounded", "[viewer][memory]") {
  const fs::path dir = test::scratch_dir("viewer_memory");
  {
    std::ofstream s(dir / "drag.txt");
    s << "resize 640 480\nwait 3\nmode dvr\nlens add pcvr 0.3 0.4 0.12\nwait 2\n";
    // 500 distinct positions (a 25 x 20 grid, 15 pixels or more apart), as a lens dragged around.
    auto move = [&](int i) { s << "lens move 0 " << 0.2 + 0.6 * (i % 25) / 25.0 << " " << 0.25 + 0.5 * (i / 25) / 20.0 << "\n"; };
    for (int i = 0; i < 20; ++i) move(i);
    s << "memory warm\n";
    for (int i = 20; i < 500; ++i) move(i);
    s << "memory moved\n";
    // 50 window sizes (each compiles the lens mode's passes for its size), then the first size
    // again; twice, so that the second round shows whether more sizes cost more.
    for (int round = 1; round <= 2; ++round) {
      for (int k = 1; k <= 50; ++k) s << "resize " << 640 + 9 * k << " " << 480 + 5 * k << "\n";
      s << "resize 640 480\nwait 3\nmemory sized" << round << "\n";
    }
    for (int i = 0; i < 20; ++i) move(i);
    s << "memory end\nquit\n";
  }
  const int code = run_viewer("--script " + (dir / "drag.txt").string(), dir);
  const std::string log = slurp(dir / "log");
  INFO(log.substr(log.size() > 4000 ? log.size() - 4000 : 0));
  REQUIRE(code == 0);
  const MemoryLine warm = memory_line(log, "warm"), moved = memory_line(log, "moved"),
                   sized1 = memory_line(log, "sized1"), sized2 = memory_line(log, "sized2"), end = memory_line(log, "end");
  INFO("rss KiB " << warm.rss_kib << " -> " << moved.rss_kib << " -> " << sized1.rss_kib << " -> " << sized2.rss_kib
                  << " -> " << end.rss_kib << "; device KiB " << warm.device_kib << " -> " << moved.device_kib << " -> "
                  << sized2.device_kib << "; images " << warm.images << " -> " << moved.images << " -> " << sized2.images
                  << "; pipelines " << warm.pipelines << " -> " << sized2.pipelines << "; graph records " << warm.records
                  << " -> " << end.records);
  // The pool holds what the last frames used: after 480 more positions the same images, read-back
  // buffers, device bytes and graph state as after 20.
  CHECK(moved.images == warm.images);
  CHECK(moved.buffers == warm.buffers);
  CHECK(moved.device_kib == warm.device_kib);
  CHECK(moved.records == warm.records);
  // Back at the first size after 50 others: no more images (a drag holds one more: the lens's last
  // position's, through one frame), the same graph state; device memory within 4 MiB of it
  // (measured: 1.3 MiB more), pipelines at their cap (16 ray-cast, 16 pass, 4 lens-compositor) or
  // below.
  for (const MemoryLine* m : {&sized1, &sized2, &end}) {
    CHECK(m->images <= warm.images);
    CHECK(m->buffers <= warm.buffers);
    CHECK(m->records == warm.records);
    CHECK(m->device_kib <= warm.device_kib + 4 * 1024);
    CHECK(m->pipelines <= 36);
  }
  // The host. Positions cost nothing (5.5 MB each before the pool: 2.7 GB here; 0 measured now).
  // Sizes cost their pipelines up to the cap, and then nothing more: measured +11 MiB after the
  // first 50 sizes and +0.6 to 1.6 MiB after the next 50 (without the viewer's fixed mmap
  // threshold, +130 to 180 MiB of heap fragments after the first 50).
  // These hold for glibc's allocator; under AddressSanitizer (./interfero test runs the viewer tests
  // there too) its own allocator keeps up to 256 MB of freed blocks in quarantine, so only the
  // engine's counts above are asserted.
#if !defined(__SANITIZE_ADDRESS__)
  CHECK(moved.rss_kib < warm.rss_kib + 16 * 1024);
  CHECK(sized1.rss_kib < warm.rss_kib + 48 * 1024);
  CHECK(sized2.rss_kib < sized1.rss_kib + 8 * 1024);
  CHECK(end.rss_kib < warm.rss_kib + 48 * 1024);
#endif
}

TEST_CASE("viewer: an edit that needs float texels uploads the volume again, and says what it cost", "[viewer]") {
  const fs::path dir = test::scratch_dir("viewer_storage");
  {
    // A float ball; with 20 kB for bricks its float texels (55 kB) would stream, so R16 to start.
    test::write_ball_nrrd(dir / "ball.nrrd", 24);
    std::ofstream(dir / "s.txt") << "mode dicvr\nwait 1\nset shear_voxels 0.5\nwait 1\nquit\n";
  }
  const int code = run_viewer("--volume " + (dir / "ball.nrrd").string() + " --device-mb 0.02 --script " +
                                  (dir / "s.txt").string(),
                              dir);
  const std::string log = slurp(dir / "log");
  INFO(log);
  REQUIRE(code == 0);
  CHECK_THAT(log, Catch::Contains("storage: float32 data as R16: the float texels would stream"));
  CHECK_THAT(log, Catch::Contains("storage: float32 data now as R32F (a shear of 0.5 voxel"));
  CHECK_THAT(log, Catch::Contains("uploading it again took"));
}

TEST_CASE("viewer: a large volume shows a coarse level at once, then refines to full resolution", "[viewer][pyramid]") {
  const fs::path dir = test::scratch_dir("viewer_preview");
  // A shell and a blob, 96^3 float32 with a sidecar; --preview-level 1 stands in for a volume large
  // enough to get one by default (more than 256 MB).
  const int n = 96;
  {
    std::vector<float> v(size_t(n) * n * n);
    for (int z = 0; z < n; ++z)
      for (int y = 0; y < n; ++y)
        for (int x = 0; x < n; ++x) {
          const double r = std::sqrt(double((x - 48) * (x - 48) + (y - 48) * (y - 48) + (z - 48) * (z - 48)));
          v[size_t(x + n * (y + n * z))] =
              float(std::exp(-std::pow((r - 30) / 4.0, 2)) +
                    0.5 * std::exp(-double((x - 40) * (x - 40) + (y - 50) * (y - 50) + (z - 45) * (z - 45)) / 60.0));
        }
    std::ofstream(dir / "vol.raw", std::ios::binary).write(reinterpret_cast<const char*>(v.data()), std::streamsize(v.size() * 4));
    std::ofstream(dir / "vol.raw.json") << R"({"dims": [96, 96, 96], "type": "float32"})";
  }
  const std::string vol = " --volume " + (dir / "vol.raw").string();
  REQUIRE(run_viewer(vol + " --preview-level 1 --frames 3 --screenshot " + (dir / "refined.png").string(), dir) == 0);
  const std::string log = slurp(dir / "log");
  INFO(log);
  CHECK_THAT(log, Catch::Contains("showing level 1 of") && Catch::Contains("(48x48x48 voxels) while its full resolution loads"));
  CHECK_THAT(log, Catch::Contains("refined from level 1 to full resolution (96x96x96 voxels)"));
  CHECK_THAT(log, Catch::Contains("level 1 differed from it by: dvr colour: largest"));
  // The screenshot waits for the full resolution: the frame a direct load shows.
  REQUIRE(run_viewer(vol + " --preview-level 0 --frames 3 --screenshot " + (dir / "direct.png").string(), dir) == 0);
  CHECK_THAT(slurp(dir / "log"), !Catch::Contains("showing level"));
  const auto refined = io::read_png(dir / "refined.png").take(), direct = io::read_png(dir / "direct.png").take();
  const auto everywhere = [](double, double) { return true; };
  CHECK(mean_diff(refined, direct, everywhere, true) < 0.5);
}

TEST_CASE("viewer: a recording is timed, of the image alone at full quality, and quiet", "[viewer][movie]") {
  const fs::path dir = test::scratch_dir("viewer_record");
  const fs::path mp4 = dir / "path.mp4";
  // Four camera steps, then 1.5 s in which nothing is drawn: a timed movie holds the last picture
  // for those 1.5 s (once, 35 frames over 9.5 s played in 1.5 s: one movie frame a frame shown).
  std::ofstream(dir / "record.txt") << "wait 2\nrecord " << mp4.string()
                                     << "\norbit 20 0\norbit 20 0\norbit 20 0\norbit 20 5\nsleep 1500\nrecord stop\n"
                                     << "screenshot " << (dir / "end.png").string() << "\nquit\n";
  REQUIRE(run_viewer("--script " + (dir / "record.txt").string(), dir) == 0);
  const std::string log = slurp(dir / "log");
  INFO(log);
  const auto at = log.find("recorded " + mp4.string() + ": ");
  REQUIRE(at != std::string::npos);
  int frames = 0;
  double secs = 0;
  REQUIRE(std::sscanf(log.c_str() + at + mp4.string().size() + 11, "%d frames, %lf s", &frames, &secs) == 2);
  INFO(frames << " frames over " << secs << " s");
  CHECK(secs >= 1.5);
  CHECK(std::abs(frames - 24.0 * secs) <= 1.5);  // 24 frames a second of what was shown
  const auto decoded = test::decode_movie(mp4);
  CHECK(int(decoded.size()) == frames);
  REQUIRE(decoded.size() >= 2);
  // The image's area, not the window with its panel (640 wide, the panel 256 of it).
  const auto end = io::read_png(dir / "end.png").take();
  CHECK(decoded.front().width == 384);
  CHECK(decoded.front().width == end.width);
  CHECK(decoded.front().height == end.height);
  // The camera moved: the last frame is not the first; and the last is the picture left on screen.
  CHECK(test::psnr(decoded.front(), decoded.back()) < 30.0);
  CHECK(test::psnr(decoded.back(), end) > 35.0);
  // libx264's settings and statistics are not printed.
  CHECK_THAT(log, !Catch::Contains("x264"));
}

TEST_CASE("viewer: an OME-Zarr store previews from its own coarse level, then shows level 0", "[viewer][zarr]") {
  const fs::path store = test::scratch_dir("viewer_zarr") / "s.zarr";
  fs::remove_all(store);
  std::ofstream((fs::create_directories(store), store / ".zattrs"))
      << R"({"multiscales": [{"axes": ["z", "y", "x"], "datasets": [{"path": "0"}, {"path": "1"}]}]})";
  for (int k = 0; k < 2; ++k) {
    const int n = 24 >> k;
    fs::create_directories(store / std::to_string(k));
    std::ofstream(store / std::to_string(k) / ".zarray")
        << "{\"zarr_format\": 2, \"shape\": [" << n << ", " << n << ", " << n << "], \"chunks\": [" << n << ", " << n
        << ", " << n << "], \"dtype\": \"|u1\", \"compressor\": null, \"fill_value\": 0}";
    std::vector<uint8_t> v(size_t(n) * n * n);
    for (size_t i = 0; i < v.size(); ++i) v[i] = uint8_t(i % 251);
    std::ofstream(store / std::to_string(k) / "0.0.0", std::ios::binary).write(reinterpret_cast<const char*>(v.data()), std::streamsize(v.size()));
  }
  REQUIRE(run_viewer("--volume " + store.string() + " --preview-level 1 --frames 3", store.parent_path()) == 0);
  const std::string log = slurp(store.parent_path() / "log");
  INFO(log);
  CHECK_THAT(log, Catch::Contains("the store's own level 1, 12x12x12 voxels"));
  CHECK_THAT(log, Catch::Contains("refined from level 1 to full resolution (24x24x24 voxels)"));
}

TEST_CASE("viewer: the panel's load, clicked, loads the scene the panel just saved", "[viewer][input]") {
  const fs::path dir = test::scratch_dir("viewer_panel_load");
  const bool ran = run_driver("viewer_panel_load", dir);
  INFO(slurp(dir.string() + ".log") << slurp(dir / "log"));
  REQUIRE(ran);
  CHECK(fs::exists(dir / "out/view/scene.json"));
  CHECK_THAT(slurp(dir / "log"), !Catch::Contains("error"));
}

TEST_CASE("viewer: the window shows the same picture after a screenshot (no red and blue swapped)", "[viewer]") {
  const fs::path dir = test::scratch_dir("viewer_shot_window");
  {
    std::ofstream s(dir / "s.txt");
    s << "panel off\nwait 2\ngrab " << (dir / "before.png").string() << "\nwait 1\nscreenshot "
      << (dir / "shot.png").string() << "\ngrab " << (dir / "after.png").string() << "\nwait 1\nquit\n";
  }
  const int code = run_viewer("--script " + (dir / "s.txt").string(), dir);
  INFO(slurp(dir / "log"));
  REQUIRE(code == 0);
  // Grabbed on the frame after the screenshot, before anything renders again; above the notices of
  // the files written (the bottom 100 rows), the same pixels.
  const auto before = io::read_png(dir / "before.png").take(), after = io::read_png(dir / "after.png").take();
  REQUIRE(before.height == after.height);
  const double image_rows = 1.0 - 100.0 / before.height;
  const auto above_notices = [&](double, double y) { return y < image_rows; };
  const double diff = mean_diff(before, after, above_notices, true);
  INFO("mean |diff| above the notices " << diff);
  const size_t bytes = 4 * size_t(before.width) * size_t(before.height - 100);
  CHECK(std::equal(before.rgba.begin(), before.rgba.begin() + long(bytes), after.rgba.begin()));
}

TEST_CASE("viewer: a key does one thing a press, held long or pressed briefly, and says what it wrote", "[viewer][input]") {
  const fs::path dir = test::scratch_dir("viewer_keys");
  const bool ran = run_driver("viewer_keys", dir);
  const std::string log = slurp(dir / "log");
  INFO(slurp(dir.string() + ".log") << log);
  REQUIRE(ran);
  const auto count = [&](const std::string& text) {
    size_t n = 0;
    for (size_t at = log.find(text); at != std::string::npos; at = log.find(text, at + 1)) ++n;
    return n;
  };
  // F12 held 2.5 s: one screenshot (once, four).
  CHECK(fs::exists(dir / "out/view/screenshot-1.png"));
  CHECK_FALSE(fs::exists(dir / "out/view/screenshot-2.png"));
  // Ctrl+S held 120 ms: saved once (once, twice).
  CHECK(count("saved the scene to out/view/scene.json") == 1);
  // A short Tab hides the panel (once, ignored), a long one shows it again (once, toggled twice).
  CHECK(count("keys: Tab: the panel") == 2);
  CHECK(count("keys: Tab: the panel hidden") == 1);
  // A notice on screen for each file written (the script's own screenshot included).
  CHECK(count("notice: screenshot out/view/screenshot-1.png") == 1);
  CHECK(count("notice: saved to out/view/scene.json") == 1);
  CHECK(count("notice: screenshot " + (dir / "before.png").string()) == 1);
}

TEST_CASE("viewer: a saved scene, loaded, gives the same pixels: the mode, the turned camera, an index-map edit", "[viewer]") {
  const fs::path dir = test::scratch_dir("viewer_round_trip");
  const auto shot = [&](const char* name) { return "wait 1\nscreenshot " + (dir / name).string() + "\n"; };
  {
    std::ofstream s(dir / "s.txt");
    s << "mode pcvr\norbit 30 10\n" << shot("turned.png") << "index-scale 1\n" << shot("edited.png")
      << "lens add dvr 0.3 0.5 0.12\ntf-opacity 4 0.2\nslab 0 40\ncontrast 0.4 1.3\n" << shot("saved.png")
      << "save " << (dir / "saved.json").string() << "\n"
      << "mode dvr\norbit -50 5\nindex-scale 2\nlens remove 0\nslab off\ncontrast auto\n" << shot("changed.png")
      << "load " << (dir / "saved.json").string() << "\n" << shot("loaded.png") << "quit\n";
  }
  const int code = run_viewer("--script " + (dir / "s.txt").string(), dir);
  INFO(slurp(dir / "log"));
  REQUIRE(code == 0);
  const auto img = [&](const char* n) { return io::read_png(dir / n).take(); };
  const auto all = [](double, double) { return true; };
  // The first index-map edit keeps f = 0 at the medium's level: a scale of 1 changes nothing.
  INFO("index-scale 1: mean |diff| " << mean_diff(img("turned.png"), img("edited.png"), all, true));
  CHECK(img("turned.png").rgba == img("edited.png").rgba);
  // The scene changed, then the saved one loaded: the picture as it was saved, byte for byte.
  INFO("changed: " << mean_diff(img("saved.png"), img("changed.png"), all, true)
                   << ", loaded: " << mean_diff(img("saved.png"), img("loaded.png"), all, true));
  CHECK(mean_diff(img("saved.png"), img("changed.png"), all, true) > 2.0);
  CHECK(img("saved.png").rgba == img("loaded.png").rgba);
  const auto j = nlohmann::json::parse(slurp(dir / "saved.json"));
  CHECK(j.value("context", "") == "pcvr");
  // (framed at the start's angles, shown 30 degrees further round)
  CHECK(j["camera"].value("fit_at_deg", nlohmann::json()) == nlohmann::json::array({45.0, 30.0}));
  CHECK(j["camera"]["azimuth_deg"].get<double>() == Approx(75.0));
}

TEST_CASE("viewer: the window's title names the volume shown and its mode", "[viewer]") {
  const fs::path dir = test::scratch_dir("viewer_title");
  test::write_ball_nrrd(dir / "ball.nrrd", 24);
  { std::ofstream(dir / "s.txt") << "wait 1\nmode pcvr\nwait 1\nquit\n"; }
  REQUIRE(run_viewer("--log-level debug --volume " + (dir / "ball.nrrd").string() + " --script " + (dir / "s.txt").string(),
                     dir) == 0);
  const std::string log = slurp(dir / "log");
  INFO(log);
  // (once, "default cell specimen" whatever was loaded)
  CHECK_THAT(log, Catch::Contains("window title: Interfero - ball.nrrd - pcvr"));
  CHECK_THAT(log, !Catch::Contains("default cell specimen"));
}

TEST_CASE("viewer: the automatic wavelength and phase are shown, and taking them over changes no pixel", "[viewer][input]") {
  const fs::path dir = test::scratch_dir("viewer_auto_values");
  const bool ran = run_driver("viewer_auto_values", dir);
  const std::string log = slurp(dir / "log");
  INFO(slurp(dir.string() + ".log") << log);
  REQUIRE(ran);
  // Each box, unticked through the window system, starts from the value the automatic rule chose
  // (the mode's scalars of the same name), which the panel showed while automatic.
  double lambda = 0, phase = 0;
  const auto lw = log.find("wavelength: taken over from the automatic value in use, ");
  const auto lp = log.find("phase_rad: taken over from the automatic value in use, ");
  REQUIRE(lw != std::string::npos);
  REQUIRE(lp != std::string::npos);
  REQUIRE(std::sscanf(log.c_str() + lw + 56, "%lf", &lambda) == 1);
  REQUIRE(std::sscanf(log.c_str() + lp + 55, "%lf", &phase) == 1);
  const auto scene = nlohmann::json::parse(slurp(dir / "scene.json"));
  const auto& pcvr = scene["modes"]["pcvr"];
  REQUIRE(pcvr["wavelength"].is_number());
  REQUIRE(pcvr["phase_rad"].is_number());
  CHECK(pcvr["wavelength"].get<double>() == Approx(lambda).epsilon(1e-8));
  CHECK(pcvr["phase_rad"].get<double>() == Approx(phase).epsilon(1e-8));
  CHECK(lambda > 0);
  // The picture is the one the automatic values gave (once, lambda 1.000 and phi 1.571 instead).
  const auto before = io::read_png(dir / "before.png").take(), after = io::read_png(dir / "after.png").take();
  CHECK(before.rgba == after.rgba);
}

TEST_CASE("viewer: new lenses go where no lens is, say their mode, and a slider's drag renders reduced frames", "[viewer][input]") {
  const fs::path dir = test::scratch_dir("viewer_lenses_editors");
  const bool ran = run_driver("viewer_lenses_editors", dir);
  const std::string log = slurp(dir / "log");
  INFO(slurp(dir.string() + ".log") << log);
  REQUIRE(ran);
  // Three lenses from "add a lens": apart (once, all at (0.5, 0.5) with r 0.15), inside the image,
  // each a mode the context (pcvr) and the others do not show.
  const auto scene = nlohmann::json::parse(slurp(dir / "lenses.json"));
  REQUIRE(scene["lenses"].size() == 3);
  const auto shot = io::read_png(dir / "lenses.png").take(), window = io::read_png(dir / "lenses_window.png").take();
  const double aspect = double(shot.width) / shot.height;
  std::set<std::string> modes = {"pcvr"};
  std::vector<std::array<double, 3>> circles;
  for (const auto& l : scene["lenses"]) {
    const auto c = l["circle"];
    circles.push_back({c[0].get<double>(), c[1].get<double>(), c[2].get<double>()});
    CHECK(modes.insert(l["mode"].get<std::string>()).second);
  }
  for (size_t i = 0; i < circles.size(); ++i) {
    const auto [x, y, r] = circles[i];
    CHECK(y - r >= 0);
    CHECK(y + r <= 1);
    CHECK((x - 0.0) * aspect >= r);
    CHECK((1.0 - x) * aspect >= r);
    for (size_t j = 0; j < i; ++j) {
      const double d = std::hypot((x - circles[j][0]) * aspect, y - circles[j][1]);
      INFO("lenses " << j << " and " << i << ": centres " << d << " apart, radii " << r << " and " << circles[j][2]);
      CHECK(d >= r + circles[j][2]);
    }
  }
  // Each lens's mode is written on the image at its top: there the window differs from the
  // screenshot (which has no labels); in a strip across the lens's middle, it does not.
  const auto mean_box = [&](double u0, double v0, double u1, double v1) {
    double sum = 0;
    size_t n = 0;
    for (int y = int(v0 * shot.height); y < int(v1 * shot.height); ++y)
      for (int x = int(u0 * shot.width); x < int(u1 * shot.width); ++x)
        for (int c = 0; c < 3; ++c, ++n)
          sum += std::abs(int(window.rgba[4 * (size_t(y) * size_t(window.width) + size_t(x)) + size_t(c)]) -
                          int(shot.rgba[4 * (size_t(y) * size_t(shot.width) + size_t(x)) + size_t(c)]));
    return n ? sum / double(n) : 0.0;
  };
  for (const auto& [x, y, r] : circles) {
    const double label_v = y - r + 12.0 / shot.height, half_w = 20.0 / shot.width, half_h = 6.0 / shot.height;
    INFO("lens at " << x << ", " << y);
    CHECK(mean_box(x - half_w, label_v - half_h, x + half_w, label_v + half_h) > 20.0);
    CHECK(mean_box(x - 0.5 * r / aspect, y - 0.1 * r, x + 0.5 * r / aspect, y + 0.1 * r) < 0.5);
  }
  // The slab's thickness dragged on the panel: once a full frame of it took over 95 ms, reduced
  // frames while it moved (once, full frames at about 1 frame/s under load), and full size again
  // after it stopped.
  const auto press = log.find("mouse press", log.find("window grabbed: "));
  REQUIRE(press != std::string::npos);
  const auto done = log.find("screenshot: " + (dir / "after_drag.png").string());
  REQUIRE(done != std::string::npos);
  std::istringstream lines(log.substr(press, done - press));
  int reduced = 0, slow_full = 0;
  std::string line, last_frame;
  for (; std::getline(lines, line);) {
    int w = 0, h = 0;
    double ms = 0;
    if (line.rfind("debug: frame ", 0) != 0) continue;
    last_frame = line;
    if (line.find("(reduced: a drag)") != std::string::npos) {
      ++reduced;
    } else if (std::sscanf(line.c_str(), "debug: frame %dx%d in %lf ms", &w, &h, &ms) == 3 && ms > 95) {
      ++slow_full;
    }
  }
  INFO(reduced << " reduced frames, " << slow_full << " full frames over 95 ms; the last: " << last_frame);
  CHECK((reduced > 0 || slow_full == 0));
  CHECK(slow_full <= 2 + 1);  // (the one that decided, the refine after the drag, and a first)
  CHECK(last_frame.find("reduced") == std::string::npos);
  CHECK(io::read_png(dir / "after_drag.png").take().width == shot.width);
}

TEST_CASE("viewer: closing while a volume loads cancels the load and ends the viewer at once", "[viewer][input]") {
  const fs::path dir = test::scratch_dir("viewer_close_loading");
  const bool ran = run_driver("viewer_close_loading", dir);
  const std::string printed = slurp(dir.string() + ".log"), log = slurp(dir / "log");
  INFO(printed << log);
  REQUIRE(ran);
  int code = -1;
  double secs = 1e9;
  REQUIRE(std::sscanf(printed.c_str() + printed.find("exit "), "exit %d after %lf s", &code, &secs) == 2);
  // The read stops at its next 16 MiB piece (600 ms here); read to the end, it takes about 2 s, and
  // the key was once ignored until the load and the upload had finished.
  CHECK(code == 0);
  CHECK(secs < 1.5);
  CHECK_THAT(log, Catch::Contains("the load was cancelled"));
  fs::remove(dir / "big.nrrd");
}

TEST_CASE("viewer: the contrast on screen is the PNG auto-contrast's rule by default, and the screenshot is what the window shows", "[viewer]") {
  const fs::path dir = test::scratch_dir("viewer_contrast");
  {
    std::ofstream s(dir / "s.txt");
    s << "panel off\nmode pcvr\nwait 2\ngrab " << (dir / "auto_window.png").string() << "\nwait 1\nscreenshot "
      << (dir / "auto.png").string() << "\ncontrast mode\nwait 1\nscreenshot " << (dir / "mode.png").string()
      << "\ncontrast 0.9 1.1\nwait 1\nscreenshot " << (dir / "window.png").string() << "\nsave "
      << (dir / "s.json").string() << "\nquit\n";
  }
  REQUIRE(run_viewer("--script " + (dir / "s.txt").string(), dir) == 0);
  const auto png = [&](const char* n) { return io::read_png(dir / n).take(); };
  // The linear luminance's P0.1 and P99.9 over the image (the PNG's bytes are sRGB-encoded).
  const auto spread = [](const io::PngImage& im) {
    const auto lin = [](uint8_t b) {
      const double c = b / 255.0;
      return c <= 0.04045 ? c / 12.92 : std::pow((c + 0.055) / 1.055, 2.4);
    };
    std::vector<double> l;
    for (size_t i = 0; i < im.rgba.size(); i += 4)
      l.push_back(0.2126 * lin(im.rgba[i]) + 0.7152 * lin(im.rgba[i + 1]) + 0.0722 * lin(im.rgba[i + 2]));
    std::sort(l.begin(), l.end());
    return std::array<double, 2>{l[size_t(0.001 * double(l.size()))], l[size_t(0.999 * double(l.size()))]};
  };
  const auto a = spread(png("auto.png")), m = spread(png("mode.png"));
  INFO("luminance P0.1..P99.9: automatic " << a[0] << ".." << a[1] << ", the mode's range " << m[0] << ".." << m[1]);
  // Stretched to about the display's whole range (each channel is mapped by the luminance's range
  // and clipped, so the result's luminance percentiles sit near 0 and 1, not on them: measured 0.035
  // and 0.94), where the mode's own [0, 1 + mu] range left PCVR a washed-out grey (0.25 to 0.63).
  CHECK(a[0] <= 0.06);
  CHECK(a[1] >= 0.9);
  CHECK(m[1] - m[0] < 0.8 * (a[1] - a[0]));
  // The window, grabbed, is the screenshot (above the notices).
  const auto w = png("auto_window.png"), shot = png("auto.png");
  REQUIRE(w.width == shot.width);
  double d = 0;
  size_t n = 0;
  for (int y = 0; y < w.height - 160; ++y)
    for (int x = 0; x < w.width; ++x, ++n)
      for (int c = 0; c < 3; ++c) d += std::abs(int(w.rgba[4 * (size_t(y) * size_t(w.width) + size_t(x)) + size_t(c)]) -
                                               int(shot.rgba[4 * (size_t(y) * size_t(w.width) + size_t(x)) + size_t(c)]));
  INFO("window against screenshot: mean |diff| " << d / double(3 * n));
  CHECK(d / double(3 * n) < 0.1);
  CHECK(png("window.png").rgba != png("mode.png").rgba);
  const auto j = nlohmann::json::parse(slurp(dir / "s.json"));
  CHECK(j["display"]["contrast"] == nlohmann::json::array({0.9, 1.1}));
}
