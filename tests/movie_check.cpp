#include "movie_check.hpp"

#include "test_support.hpp"

extern "C" {
#include <libavcodec/avcodec.h>
#include <libavformat/avformat.h>
}

#include <algorithm>
#include <cmath>

namespace interfero::test {

std::vector<io::PngImage> decode_movie(const std::filesystem::path& file) {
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

}  // namespace interfero::test
