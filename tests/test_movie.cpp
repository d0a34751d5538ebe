// `render --turntable N --movie FILE.mp4` (io/movie.hpp): the movie decoded back with libavcodec has
// N frames, each the PNG frame the turntable wrote to within a stated PSNR.
#include "test_support.hpp"

#include <interfero/io/image_io.hpp>

extern "C" {
#include <libavcodec/avcodec.h>
#include <libavformat/avformat.h>
}

#include <sys/wait.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>

namespace fs = std::filesystem;
using namespace interfero;

namespace {

// Every frame of the file's video stream as 8-bit R'G'B' (BT.709 limited range back to full).
std::vector<io::PngImage> decode_all(const fs::path& file) {
  std::vector<io::PngImage> frames;
  AVFormatContext* fmt = nullptr;
  REQUIRE(avformat_open_input(&fmt, file.c_str(), nullptr, nullptr) == 0);
  REQUIRE(avformat_find_stream_info(fmt, nullptr) >= 0);
  const int si = av_find_best_stream(fmt, AVMEDIA_TYPE_VIDEO, -1, -1, nullptr, 0);
  REQUIRE(si >= 0);
  const AVCodec* codec = avcodec_find_decoder(fmt->streams[si]->codecpar->codec_id);
  REQUIRE(codec);
  CHECK(fmt->streams[si]->codecpar->codec_id == AV_CODEC_ID_H264);
  AVCodecContext* dec = avcodec_alloc_context3(codec);
  avcodec_parameters_to_context(dec, fmt->streams[si]->codecpar);
  REQUIRE(avcodec_open2(dec, codec, nullptr) == 0);
  AVPacket* pkt = av_packet_alloc();
  AVFrame* f = av_frame_alloc();
  auto take = [&]() {
    while (avcodec_receive_frame(dec, f) == 0) {
      REQUIRE(f->format == AV_PIX_FMT_YUV420P);
      io::PngImage img;
      img.width = f->width;
      img.height = f->height;
      img.rgba.resize(size_t(4) * size_t(f->width) * size_t(f->height));
      for (int y = 0; y < f->height; ++y)
        for (int x = 0; x < f->width; ++x) {
          const double Y = (f->data[0][y * f->linesize[0] + x] - 16.0) / 219.0;
          const double cb = (f->data[1][(y / 2) * f->linesize[1] + x / 2] - 128.0) / 224.0;
          const double cr = (f->data[2][(y / 2) * f->linesize[2] + x / 2] - 128.0) / 224.0;
          const double r = Y + 1.5748 * cr, b = Y + 1.8556 * cb, g = (Y - 0.2126 * r - 0.0722 * b) / 0.7152;
          uint8_t* p = &img.rgba[4 * (size_t(y) * size_t(f->width) + size_t(x))];
          p[0] = uint8_t(std::clamp(std::lround(255 * r), 0L, 255L));
          p[1] = uint8_t(std::clamp(std::lround(255 * g), 0L, 255L));
          p[2] = uint8_t(std::clamp(std::lround(255 * b), 0L, 255L));
          p[3] = 255;
        }
      frames.push_back(std::move(img));
    }
  };
  while (av_read_frame(fmt, pkt) >= 0) {
    if (pkt->stream_index == si) {
      REQUIRE(avcodec_send_packet(dec, pkt) == 0);
      take();
    }
    av_packet_unref(pkt);
  }
  avcodec_send_packet(dec, nullptr);
  take();
  av_frame_free(&f);
  av_packet_free(&pkt);
  avcodec_free_context(&dec);
  avformat_close_input(&fmt);
  return frames;
}

// PSNR of the RGB bytes over the movie's (even-cropped) frame.
double psnr(const io::PngImage& png, const io::PngImage& movie) {
  double se = 0;
  size_t n = 0;
  for (int y = 0; y < movie.height; ++y)
    for (int x = 0; x < movie.width; ++x)
      for (int c = 0; c < 3; ++c) {
        const double d = double(png.rgba[4 * (size_t(y) * size_t(png.width) + size_t(x)) + size_t(c)]) -
                         double(movie.rgba[4 * (size_t(y) * size_t(movie.width) + size_t(x)) + size_t(c)]);
        se += d * d;
        ++n;
      }
  return se == 0 ? 99.0 : 10.0 * std::log10(255.0 * 255.0 / (se / double(n)));
}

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
  const auto frames = decode_all(mp4);
  REQUIRE(frames.size() == 6);
  for (size_t k = 0; k < frames.size(); ++k) {
    CHECK(frames[k].width == 192);
    CHECK(frames[k].height == 144);
    auto png = io::read_png(dir / "frames" / fmt::format("dvr-{:03d}.png", k)).take();
    const double db = psnr(png, frames[k]);
    INFO("frame " << k << ": " << db << " dB");
    // At the default crf 18, 4:2:0 chroma: measured 36.3-37.3 dB on lavapipe's DVR frames (Cb and Cr
    // swapped in the encoder: 32-34 dB).
    CHECK(db > 35.0);
    // Each frame is its own turntable frame, not another's.
    if (k > 0) {
      auto other = io::read_png(dir / "frames" / fmt::format("dvr-{:03d}.png", k - 1)).take();
      CHECK(psnr(other, frames[k]) < db);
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
