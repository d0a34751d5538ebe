#include <interfero/io/volume_io.hpp>

#include <interfero/io/reader.hpp>
#include <interfero/io/source.hpp>

#include <unistd.h>

#include <zlib.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <thread>

namespace interfero::io {

namespace fs = std::filesystem;

Result<ByteBuffer> gunzip_bounded(std::span<const std::byte> in, uint64_t limit, const std::string& name) {
  return inflate_bounded(in, limit, name, false);
}

Result<ByteBuffer> inflate_bounded(std::span<const std::byte> in, uint64_t limit, const std::string& name, bool raw) {
  const char* what = raw ? "deflated data" : "gzip data";
  ByteBuffer out;
  z_stream zs{};
  // Raw deflate has no header; otherwise zlib or gzip, detected from the header.
  if (inflateInit2(&zs, raw ? -15 : 15 + 32) != Z_OK) return internal_error("zlib init failed");
  zs.next_in = reinterpret_cast<Bytef*>(const_cast<std::byte*>(in.data()));
  zs.avail_in = uInt(std::min<size_t>(in.size(), UINT32_MAX));
  int rc = Z_OK;
  while (rc != Z_STREAM_END) {
    if (out.size() >= limit) {
      inflateEnd(&zs);
      return input_error(fmt::format("{}: the {} expands beyond {} bytes; the file is corrupt", name, what, limit));
    }
    const size_t chunk = size_t(std::min<uint64_t>(limit - out.size(), 1u << 24));
    const size_t before = out.size();
    out.resize(before + chunk);
    zs.next_out = reinterpret_cast<Bytef*>(out.data() + before);
    zs.avail_out = uInt(chunk);
    rc = inflate(&zs, Z_NO_FLUSH);
    out.resize(before + (chunk - zs.avail_out));
    if (rc == Z_BUF_ERROR && zs.avail_in == 0) break;  // truncated stream
    if (rc != Z_OK && rc != Z_STREAM_END) {
      inflateEnd(&zs);
      return input_error(fmt::format("{}: the {} is corrupt ({})", name, what, zs.msg ? zs.msg : "inflate failed"));
    }
  }
  inflateEnd(&zs);
  if (rc != Z_STREAM_END) return input_error(fmt::format("{}: the {} is truncated", name, what));
  return out;
}

uint64_t read_counted(std::istream& in, std::byte* dst, uint64_t n, ReadProgress* progress) {
  constexpr uint64_t kPiece = uint64_t(16) << 20;
  // (tests of a cancelled load: a read slow enough to be cancelled in its middle)
  static const int delay_ms = [] {
    const char* e = std::getenv("INTERFERO_TEST_READ_PIECE_DELAY_MS");
    return e ? std::clamp(std::atoi(e), 0, 10000) : 0;
  }();
  uint64_t got = 0;
  while (got < n) {
    if (progress && progress->cancelled) break;
    if (delay_ms > 0) std::this_thread::sleep_for(std::chrono::milliseconds(delay_ms));
    const uint64_t want = std::min(kPiece, n - got);
    in.read(reinterpret_cast<char*>(dst + got), std::streamsize(want));
    const uint64_t r = uint64_t(in.gcount());
    got += r;
    if (progress) progress->done += r;
    if (r < want) break;
  }
  return got;
}

bool is_gzip(std::span<const std::byte> b) {
  return b.size() >= 2 && std::to_integer<uint8_t>(b[0]) == 0x1f && std::to_integer<uint8_t>(b[1]) == 0x8b;
}

Result<scene::Volume> open_volume(const fs::path& file, VolumeFileInfo* info, ReadProgress* progress,
                                  const VolumeReadOptions& options) {
  VolumeFileInfo local;
  IFO_TRY(source, Source::open(file, progress, options, info ? *info : local));
  return ReaderRegistry::builtin().read(source);
}

uint64_t VolumeReadOptions::default_map_above() {
  const long pages = sysconf(_SC_PHYS_PAGES), page = sysconf(_SC_PAGESIZE);
  return pages > 0 && page > 0 ? uint64_t(pages) * uint64_t(page) / 2 : (uint64_t(8) << 30);
}

}  // namespace interfero::io
