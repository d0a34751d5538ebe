#include <interfero/io/movie.hpp>

extern "C" {
#include <libavcodec/avcodec.h>
#include <libavformat/avformat.h>
#include <libavutil/log.h>
#include <libavutil/opt.h>
}

#include <interfero/core/atomic_file.hpp>

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <optional>

namespace fs = std::filesystem;

namespace interfero::io {

namespace {
std::string av_message(int err) {
  char buf[AV_ERROR_MAX_STRING_SIZE] = {};
  av_strerror(err, buf, sizeof buf);
  return buf;
}

// sRGB-encoded 8-bit R'G'B' to BT.709 limited-range Y'CbCr (Y' 16-235, Cb/Cr 16-240).
inline void rgb_to_ycbcr(double r, double g, double b, double* y, double* cb, double* cr) {
  const double ey = 0.2126 * r + 0.7152 * g + 0.0722 * b;  // of [0, 1] values
  *y = 16.0 + 219.0 * ey;
  *cb = 128.0 + 224.0 * (b - ey) / 1.8556;
  *cr = 128.0 + 224.0 * (r - ey) / 1.5748;
}
inline uint8_t clamp8(double v) { return uint8_t(std::clamp(std::lround(v), 0L, 255L)); }
}  // namespace

struct MovieWriter::Impl {
  fs::path file;
  std::optional<AtomicFile> out;  // libavformat writes its temporary by name; removed unless committed
  int width = 0, height = 0;  // the frames'; the movie's are cropped to even
  AVFormatContext* fmt = nullptr;
  AVCodecContext* enc = nullptr;
  AVStream* stream = nullptr;
  AVFrame* frame = nullptr;
  AVPacket* packet = nullptr;
  int64_t next_pts = 0;

  ~Impl() {
    av_frame_free(&frame);
    av_packet_free(&packet);
    avcodec_free_context(&enc);
    if (fmt) {
      if (fmt->pb) avio_closep(&fmt->pb);
      avformat_free_context(fmt);
    }
  }

  // Everything the encoder has ready, to the file.
  Status drain() {
    for (;;) {
      const int rc = avcodec_receive_packet(enc, packet);
      if (rc == AVERROR(EAGAIN) || rc == AVERROR_EOF) return Ok{};
      if (rc < 0) return internal_error(fmt::format("{}: the H.264 encoder failed ({})", file.string(), av_message(rc)));
      // (every frame lasts one frame time: a packet of duration 0 lets the MP4 muxer give the last
      // sample no time, and a demuxer then drops it — 54 of 55 frames decoded, seen 2026-12-22)
      if (packet->duration <= 0) packet->duration = 1;
      av_packet_rescale_ts(packet, enc->time_base, stream->time_base);
      packet->stream_index = stream->index;
      const int w = av_interleaved_write_frame(fmt, packet);
      if (w < 0) return input_error(fmt::format("{}: writing failed ({})", file.string(), av_message(w)));
    }
  }
};

MovieWriter::MovieWriter(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
MovieWriter::~MovieWriter() = default;
int MovieWriter::frames() const { return int(impl_->next_pts); }

Result<std::unique_ptr<MovieWriter>> MovieWriter::open(const fs::path& file, int width, int height,
                                                       const MovieOptions& o, const std::vector<fs::path>& protected_inputs) {
  for (const auto& in : protected_inputs)
    if (same_file(in, file)) return input_error(fmt::format("{}: is an input of this run; not overwritten", file.string()));
  if (!(o.fps > 0 && o.fps <= 240)) return input_error(fmt::format("--fps {}: 0 to 240 frames a second", o.fps));
  if (o.crf < 0 || o.crf > 51) return input_error(fmt::format("--crf {}: 0 to 51", o.crf));
  if (width < 2 || height < 2) return input_error(fmt::format("{}: a movie needs frames of at least 2x2 pixels", file.string()));
  auto I = std::make_unique<Impl>();
  I->file = file;
  I->width = width;
  I->height = height;
  IFO_TRY(out, AtomicFile::create(file));
  I->out.emplace(std::move(out));
  const std::string part = I->out->temporary().string();
  // libx264 reports its settings and statistics through libav's log (about 20 lines a movie, on the
  // console of a viewer that records): only errors are printed.
  av_log_set_level(AV_LOG_ERROR);
  const AVCodec* codec = avcodec_find_encoder_by_name("libx264");
  if (!codec) codec = avcodec_find_encoder(AV_CODEC_ID_H264);
  if (!codec) return internal_error("this libavcodec has no H.264 encoder (Debian's is built with libx264)");
  if (avformat_alloc_output_context2(&I->fmt, nullptr, "mp4", part.c_str()) < 0 || !I->fmt)
    return internal_error("libavformat has no MP4 muxer");
  I->stream = avformat_new_stream(I->fmt, nullptr);
  I->enc = avcodec_alloc_context3(codec);
  I->frame = av_frame_alloc();
  I->packet = av_packet_alloc();
  if (!I->stream || !I->enc || !I->frame || !I->packet) return internal_error("out of memory opening a movie");
  I->enc->width = width & ~1;
  I->enc->height = height & ~1;
  I->enc->pix_fmt = AV_PIX_FMT_YUV420P;
  I->enc->time_base = av_inv_q(av_d2q(o.fps, 100000));
  I->enc->framerate = av_d2q(o.fps, 100000);
  I->enc->colorspace = AVCOL_SPC_BT709;
  I->enc->color_primaries = AVCOL_PRI_BT709;
  I->enc->color_trc = AVCOL_TRC_IEC61966_2_1;  // (the frames are sRGB-encoded)
  I->enc->color_range = AVCOL_RANGE_MPEG;
  I->enc->gop_size = 48;
  if (I->fmt->oformat->flags & AVFMT_GLOBALHEADER) I->enc->flags |= AV_CODEC_FLAG_GLOBAL_HEADER;
  av_opt_set(I->enc->priv_data, "crf", std::to_string(o.crf).c_str(), 0);
  av_opt_set(I->enc->priv_data, "preset", "medium", 0);
  if (const int rc = avcodec_open2(I->enc, codec, nullptr); rc < 0)
    return internal_error(fmt::format("the H.264 encoder does not open ({})", av_message(rc)));
  if (avcodec_parameters_from_context(I->stream->codecpar, I->enc) < 0) return internal_error("movie stream parameters");
  I->stream->time_base = I->enc->time_base;
  if (const int rc = avio_open(&I->fmt->pb, part.c_str(), AVIO_FLAG_WRITE); rc < 0)
    return input_error(fmt::format("{}: cannot be written ({})", file.string(), av_message(rc)));
  if (const int rc = avformat_write_header(I->fmt, nullptr); rc < 0)
    return input_error(fmt::format("{}: cannot be written ({})", file.string(), av_message(rc)));
  I->frame->format = I->enc->pix_fmt;
  I->frame->width = I->enc->width;
  I->frame->height = I->enc->height;
  if (av_frame_get_buffer(I->frame, 0) < 0) return internal_error("out of memory for a movie frame");
  return std::unique_ptr<MovieWriter>(new MovieWriter(std::move(I)));
}

Status MovieWriter::add(const PngImage& img) {
  Impl& I = *impl_;
  if (img.width != I.width || img.height != I.height)
    return internal_error(fmt::format("a movie frame of {}x{} where the movie's are {}x{}", img.width, img.height, I.width, I.height));
  if (av_frame_make_writable(I.frame) < 0) return internal_error("a movie frame cannot be written");
  const int w = I.enc->width, h = I.enc->height;
  auto px = [&](int x, int y, int c) { return double(img.rgba[4 * (size_t(y) * size_t(img.width) + size_t(x)) + size_t(c)]) / 255.0; };
  // Each 2x2 block once: its four luma values, and its chroma as their mean (the size is even).
  for (int y = 0; y < h; y += 2)
    for (int x = 0; x < w; x += 2) {
      double scb = 0, scr = 0;
      for (int dy = 0; dy < 2; ++dy)
        for (int dx = 0; dx < 2; ++dx) {
          double yy, cb, cr;
          rgb_to_ycbcr(px(x + dx, y + dy, 0), px(x + dx, y + dy, 1), px(x + dx, y + dy, 2), &yy, &cb, &cr);
          I.frame->data[0][size_t(y + dy) * size_t(I.frame->linesize[0]) + size_t(x + dx)] = clamp8(yy);
          scb += cb;
          scr += cr;
        }
      I.frame->data[1][size_t(y / 2) * size_t(I.frame->linesize[1]) + size_t(x / 2)] = clamp8(scb / 4);
      I.frame->data[2][size_t(y / 2) * size_t(I.frame->linesize[2]) + size_t(x / 2)] = clamp8(scr / 4);
    }
  I.frame->pts = I.next_pts++;
  if (const int rc = avcodec_send_frame(I.enc, I.frame); rc < 0)
    return internal_error(fmt::format("{}: the H.264 encoder refused a frame ({})", I.file.string(), av_message(rc)));
  return I.drain();
}

Status MovieWriter::finish() {
  Impl& I = *impl_;
  if (const int rc = avcodec_send_frame(I.enc, nullptr); rc < 0 && rc != AVERROR_EOF)
    return internal_error(fmt::format("{}: the encoder does not flush ({})", I.file.string(), av_message(rc)));
  IFO_TRY_STATUS(I.drain());
  if (const int rc = av_write_trailer(I.fmt); rc < 0)
    return input_error(fmt::format("{}: writing failed ({})", I.file.string(), av_message(rc)));
  if (const int rc = avio_closep(&I.fmt->pb); rc < 0)
    return input_error(fmt::format("{}: writing failed ({})", I.file.string(), av_message(rc)));
  IFO_TRY_STATUS(I.out->commit());
  return Ok{};
}

}  // namespace interfero::io
