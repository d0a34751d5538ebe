#include "byte_stream.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cstring>
#include <vector>

namespace interfero::io::detail {

namespace {
// Input pages are let go in pieces of this size behind the reader.
constexpr uint64_t kReleaseEvery = uint64_t(64) << 20;

class MappedStream final : public ByteStream {
 public:
  MappedStream(std::shared_ptr<const MappedFile> f, uint64_t offset, std::string name)
      : f_(std::move(f)), pos_(offset), released_(offset), name_(std::move(name)) {}
  Status read(std::byte* out, uint64_t n) override {
    const uint64_t size = f_->bytes().size();
    if (pos_ > size || size - pos_ < n) return input_error(fmt::format("{}: truncated: the data ends before the volume does", name_));
    std::memcpy(out, f_->bytes().data() + pos_, n);
    pos_ += n;
    if (pos_ - released_ >= kReleaseEvery) {
      f_->release(released_, pos_ - released_);
      released_ = pos_;
    }
    return Ok{};
  }

 private:
  std::shared_ptr<const MappedFile> f_;
  uint64_t pos_, released_;
  std::string name_;
};

class InflateStream final : public ByteStream {
 public:
  InflateStream(std::shared_ptr<const MappedFile> f, uint64_t offset, std::string name)
      : f_(std::move(f)), offset_(offset), released_(offset), name_(std::move(name)) {}
  ~InflateStream() override {
    if (open_) inflateEnd(&zs_);
  }
  Status start() {
    if (inflateInit2(&zs_, 15 + 32) != Z_OK) return internal_error("zlib init failed");
    open_ = true;
    const auto in = f_->bytes().subspan(std::min<size_t>(offset_, f_->bytes().size()));
    zs_.next_in = reinterpret_cast<Bytef*>(const_cast<std::byte*>(in.data()));
    avail_total_ = in.size();
    return Ok{};
  }
  Status read(std::byte* out, uint64_t n) override {
    while (n > 0) {
      if (ended_) return input_error(fmt::format("{}: the gzip data ends before the volume does", name_));
      // zlib counts in 32 bits: feed and take at most 1 GiB at a time.
      if (zs_.avail_in == 0 && avail_total_ > 0) {
        zs_.avail_in = uInt(std::min<uint64_t>(avail_total_, uint64_t(1) << 30));
        avail_total_ -= zs_.avail_in;
      }
      const uInt want = uInt(std::min<uint64_t>(n, uint64_t(1) << 30));
      zs_.next_out = reinterpret_cast<Bytef*>(out);
      zs_.avail_out = want;
      const int rc = inflate(&zs_, Z_NO_FLUSH);
      const uint64_t got = want - zs_.avail_out;
      out += got;
      n -= got;
      if (rc == Z_STREAM_END) ended_ = true;
      else if (rc == Z_BUF_ERROR && zs_.avail_in == 0 && avail_total_ == 0)
        return input_error(fmt::format("{}: the gzip data is truncated", name_));
      else if (rc != Z_OK && rc != Z_BUF_ERROR)
        return input_error(fmt::format("{}: the gzip data is corrupt ({})", name_, zs_.msg ? zs_.msg : "inflate failed"));
      const uint64_t consumed = uint64_t(reinterpret_cast<const std::byte*>(zs_.next_in) - f_->bytes().data());
      if (consumed - released_ >= kReleaseEvery) {
        f_->release(released_, consumed - released_);
        released_ = consumed;
      }
    }
    return Ok{};
  }

 private:
  std::shared_ptr<const MappedFile> f_;
  uint64_t offset_, released_;
  std::string name_;
  z_stream zs_{};
  uint64_t avail_total_ = 0;
  bool open_ = false, ended_ = false;
};
}  // namespace

Status ByteStream::skip(uint64_t n) {
  std::vector<std::byte> sink(size_t(std::min<uint64_t>(n, uint64_t(1) << 20)));
  while (n > 0) {
    const uint64_t k = std::min<uint64_t>(n, sink.size());
    IFO_TRY_STATUS(read(sink.data(), k));
    n -= k;
  }
  return Ok{};
}

std::unique_ptr<ByteStream> mapped_stream(std::shared_ptr<const MappedFile> file, uint64_t offset, std::string name) {
  return std::make_unique<MappedStream>(std::move(file), offset, std::move(name));
}

Result<std::unique_ptr<ByteStream>> inflate_stream(std::shared_ptr<const MappedFile> file, uint64_t offset, std::string name) {
  auto s = std::make_unique<InflateStream>(std::move(file), offset, std::move(name));
  IFO_TRY_STATUS(s->start());
  return std::unique_ptr<ByteStream>(std::move(s));
}

}  // namespace interfero::io::detail
