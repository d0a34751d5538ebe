#include <interfero/io/source.hpp>

#include <interfero/io/volume_io.hpp>

#include "mapped_note.hpp"

#include <zlib.h>

#include <fstream>

namespace interfero::io {

namespace fs = std::filesystem;

namespace {

// `expected`: the caller already added the file's size to the progress total.
Result<ByteBuffer> read_all(const fs::path& file, ReadProgress* progress, bool expected) {
  std::ifstream f(file, std::ios::binary);
  if (!f) return input_error(fmt::format("{}: cannot be opened (permission?)", file.string()));
  f.seekg(0, std::ios::end);
  const auto size = f.tellg();
  if (size < 0) return input_error(fmt::format("{}: cannot be read", file.string()));
  ByteBuffer bytes(static_cast<size_t>(size));
  f.seekg(0);
  if (progress && !expected) progress->total += uint64_t(size);
  const uint64_t got = read_counted(f, bytes.data(), uint64_t(size), progress);
  if (progress && progress->cancelled) return input_error(fmt::format("{}: the read was cancelled", file.string()));
  if (got != uint64_t(size)) return input_error(fmt::format("{}: read failed", file.string()));
  return bytes;
}

// As much of a gzip stream's start as `in` inflates to, at most `want` bytes; a corrupt or short
// stream gives what it gave before (a sniff's bytes, not the content: content() says what is wrong).
ByteBuffer inflate_prefix(std::span<const std::byte> in, size_t want) {
  ByteBuffer out(want);
  z_stream zs{};
  if (inflateInit2(&zs, 15 + 32) != Z_OK) return {};
  zs.next_in = reinterpret_cast<Bytef*>(const_cast<std::byte*>(in.data()));
  zs.avail_in = uInt(in.size());
  zs.next_out = reinterpret_cast<Bytef*>(out.data());
  zs.avail_out = uInt(want);
  while (zs.avail_out > 0) {
    const int rc = inflate(&zs, Z_NO_FLUSH);
    if (rc != Z_OK) break;
  }
  out.resize(want - zs.avail_out);
  inflateEnd(&zs);
  return out;
}

// The decode cache bound to an input: a decode of `source` (the data's file) is keyed by it, by
// `header`, the file opened (a detached header, a sidecar; the same file for most formats), so that
// an edit of either is a new decode, and by the read options that change the voxels.
DecodeCache decode_cache_for(const fs::path& header, const fs::path& cache_dir, int channel, VolumeFileInfo& fi) {
  return [header, cache_dir, channel, &fi](scene::Volume geometry, const SliceDecoder& decode, const fs::path& source) {
    std::error_code ec;
    CacheKey key{{source}, fmt::format("channel {}", channel)};
    if (!fs::equivalent(source, header, ec)) key.files.push_back(header);
    return decode_through_cache(key, std::move(geometry), decode, cache_dir, &fi.notes);
  };
}

}  // namespace

Result<Source> Source::open(const fs::path& path, ReadProgress* progress, const VolumeReadOptions& options,
                            VolumeFileInfo& info) {
  Source s;
  s.path_ = path;
  s.name_ = path.string();
  s.options_ = &options;
  s.progress_ = progress;
  s.info_ = &info;
  s.cache_dir_ = options.cache_dir.empty() ? default_cache_dir() : options.cache_dir;
  s.cache_ = decode_cache_for(path, s.cache_dir_, options.channel, info);
  std::error_code ec;
  if (!fs::exists(path, ec)) return input_error(fmt::format("{}: no such file", s.name_));
  s.folder_ = fs::is_directory(path, ec);
  if (s.folder_) return s;
  std::ifstream f(path, std::ios::binary);
  if (!f) return input_error(fmt::format("{}: cannot be opened (permission?)", s.name_));
  ByteBuffer first(kHeadBytes);
  f.read(reinterpret_cast<char*>(first.data()), std::streamsize(first.size()));
  first.resize(size_t(f.gcount()));
  if (first.empty()) return input_error(fmt::format("{}: the file is empty", s.name_));
  const uint64_t size = fs::file_size(path, ec);
  s.size_ = ec ? first.size() : size;
  s.gzip_ = is_gzip(first);
  info.gzip = s.gzip_;
  s.head_ = s.gzip_ ? inflate_prefix(first, kHeadBytes) : std::move(first);
  return s;
}

Result<std::span<const std::byte>> Source::content() {
  if (!content_) {
    IFO_TRY(bytes, read_all(path_, progress_, false));
    if (gzip_) {
      // Deflate expands at most ~1032:1.
      IFO_TRY(plain, gunzip_bounded(bytes, uint64_t(bytes.size()) * 1100 + (1u << 20), name_));
      bytes = std::move(plain);
    }
    content_ = std::move(bytes);
  }
  return std::span<const std::byte>(*content_);
}

Result<std::shared_ptr<const MappedFile>> Source::mapping() {
  if (!mapping_) {
    IFO_TRY(m, MappedFile::open(path_));
    mapping_ = std::move(m);
  }
  return mapping_;
}

Result<ByteBuffer> Source::read_file(const fs::path& file, bool listed, bool expected) {
  IFO_TRY(bytes, read_all(file, progress_, expected));
  if (listed) info_->data_files.push_back(file);
  return bytes;
}

DecodeCache Source::cache_keyed_by(const fs::path& header) const {
  return decode_cache_for(header, cache_dir_, options_->channel, *info_);
}

void Source::note_mapped(const fs::path& file, uint64_t bytes, bool in_place) {
  io::note_mapped(file, bytes, in_place ? &info_->notes : nullptr, progress_);
}

}  // namespace interfero::io
