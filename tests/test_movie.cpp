// `render --turntable N --movie FILE.mp4` (io/movie.hpp): the movie decoded back with libavcodec has
// N frames, each the PNG frame the turntable wrote to within a stated PSNR.
#include "movie_check.hpp"
#include "test_support.hpp"

#include <interfero/io/image_io.hpp>

#include <sys/wait.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>

namespace fs = std::filesystem;
using namespace interfero;

namespace {

int run(const std::string& args, const fs::path& log) {
  const int status = std::system((std::string(INTERFERO_BIN) + " " + args + " >" + log.string() + " 2>&1").c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

}  // namespace

TEST_CASE("render --turntable N --movie: N H.264 frames, each the turntable's PNG within a PSNR bound", "[movie][gpu]") {
  const fs::path dir = test::scratch_dir("movie");
  const fs::path mp4 = dir / "turn.mp4";
  // An odd width: the movie crops to even (4:2:0).
  const std::string args = "--validate render --mode dvr --mode pcvr --size 193x144 --turntable 6 --fps 12 --out " +
                           (dir / "frames").string() + " --movie " + mp4.string();
  REQUIRE(run(args, dir / "log") == 0);
  const auto frames = test::decode_movie(mp4);
  REQUIRE(frames.size() == 6);
  for (size_t k = 0; k < frames.size(); ++k) {
    CHECK(frames[k].width == 192);
    CHECK(frames[k].height == 144);
    auto png = io::read_png(dir / "frames" / fmt::format("dvr-{:03d}.png", k)).take();
    const double db = test::psnr(png, frames[k]);
    INFO("frame " << k << ": " << db << " dB");
    // At the default crf 18, 4:2:0 chroma: measured 36.3-37.3 dB on lavapipe's DVR frames (Cb and Cr
    // swapped in the encoder: 32-34 dB).
    CHECK(db > 35.0);
    // Each frame is its own turntable frame, not another's.
    if (k > 0) {
      auto other = io::read_png(dir / "frames" / fmt::format("dvr-{:03d}.png", k - 1)).take();
      CHECK(test::psnr(other, frames[k]) < db);
    }
  }
  CHECK_FALSE(fs::exists(mp4.string() + ".part"));
  // Bad requests are one error line, and nothing is written.
  CHECK(run("render --mode dvr --size 16x12 --movie " + (dir / "no.mp4").string() + " --out " + (dir / "x").string(),
            dir / "log2") == 1);
  CHECK_FALSE(fs::exists(dir / "no.mp4"));
  CHECK(run("render --mode dvr --size 16x12 --turntable 2 --crf 99 --movie " + (dir / "bad.mp4").string() + " --out " +
                (dir / "y").string(),
            dir / "log3") == 1);
  CHECK_FALSE(fs::exists(dir / "bad.mp4"));
}
