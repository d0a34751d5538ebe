#pragma once
// One input as every reader sees it (io/reader.hpp): a file or a folder, with what a reader needs
// of it — its first bytes for a sniff, its whole content (a gzip stream inflated), its mapping, the
// files read beside it — and the read's options, progress, decode cache and findings for `info`.
// A reader asks for what it uses; nothing is read before it asks, except the first bytes.
#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <span>
#include <string>

#include <interfero/core/error.hpp>
#include <interfero/core/mapped_file.hpp>
#include <interfero/io/decode_cache.hpp>
#include <interfero/io/read_progress.hpp>
#include <interfero/io/volume_info.hpp>

namespace interfero::io {

class Source {
 public:
  // `info` outlives the source: the readers write their findings into it.
  static Result<Source> open(const std::filesystem::path& path, ReadProgress* progress, const VolumeReadOptions& options,
                             VolumeFileInfo& info);

  const std::filesystem::path& path() const { return path_; }
  const std::string& name() const { return name_; }  // as messages print it
  bool is_folder() const { return folder_; }
  uint64_t size() const { return size_; }             // on disk, in bytes (0 for a folder)
  bool gzip() const { return gzip_; }                 // the file is a gzip stream
  // Larger than options().map_above (never when it is 0): a reader maps it where it can, rather than
  // reading it.
  bool large() const { return options_->map_above > 0 && size_ > options_->map_above; }
  // The content's first bytes (at most kHeadBytes; a gzip stream's inflated), for a sniff.
  std::span<const std::byte> head() const { return head_; }
  static constexpr size_t kHeadBytes = size_t(64) << 10;

  // The whole content, read once (counted in the progress); a gzip stream inflated, bounded by what
  // deflate can expand to.
  Result<std::span<const std::byte>> content();
  // The file as it lies on disk (a gzip stream stays one).
  Result<std::shared_ptr<const MappedFile>> mapping();
  // Another file of the same input (data beside a header), read whole, counted in the progress and
  // listed among the input's files (VolumeFileInfo::data_files) unless `listed` is false (a
  // folder's slices: the folder is the input). `expected`: its size is already in the progress's
  // total (a folder counts its files first).
  Result<ByteBuffer> read_file(const std::filesystem::path& file, bool listed = true, bool expected = false);
  // A mapped file's note for `info` and the progress bar full at once (mapped: nothing is read now).
  // `in_place`: the voxels are used as they lie (else the decode cache said its own note).
  void note_mapped(const std::filesystem::path& file, uint64_t bytes, bool in_place);

  const VolumeReadOptions& options() const { return *options_; }
  ReadProgress* progress() const { return progress_; }
  VolumeFileInfo& info() const { return *info_; }
  // Decodes a volume once into the cache, keyed by the data's file, this input's file (a detached
  // header, a sidecar) and the options that change the voxels.
  const DecodeCache& cache() const { return cache_; }
  // The same keyed by another header too (a raw file's sidecar beside it: its edit is a new decode).
  DecodeCache cache_keyed_by(const std::filesystem::path& header) const;
  const std::filesystem::path& cache_dir() const { return cache_dir_; }

 private:
  Source() = default;
  std::filesystem::path path_, cache_dir_;
  std::string name_;
  bool folder_ = false, gzip_ = false;
  uint64_t size_ = 0;
  ByteBuffer head_;
  std::optional<ByteBuffer> content_;
  std::shared_ptr<const MappedFile> mapping_;
  const VolumeReadOptions* options_ = nullptr;
  ReadProgress* progress_ = nullptr;
  VolumeFileInfo* info_ = nullptr;
  DecodeCache cache_;
};

}  // namespace interfero::io
