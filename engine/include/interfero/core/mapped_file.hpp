#pragma once
// A file mapped read-only into memory (a private mapping: nothing is ever written back), or bytes
// borrowed read-only from another owner (borrow). A mapping's pages
// are read on first touch and are the kernel's to drop and read again: a volume kept this way can
// be larger than the host's memory, as long as no one pass needs all of it at once.
#include <cstddef>
#include <filesystem>
#include <memory>
#include <span>

#include <interfero/core/error.hpp>

namespace interfero {

class MappedFile {
 public:
  // The whole file; an input error naming it when it cannot be opened or mapped (an empty file
  // maps to no bytes).
  static Result<std::shared_ptr<const MappedFile>> open(const std::filesystem::path& file);
  // Bytes another owner holds (a numpy array's buffer), kept alive by `owner` as long as this is:
  // a volume then uses them in place like a mapped file's. release() leaves them alone.
  static std::shared_ptr<const MappedFile> borrow(std::span<const std::byte> bytes, std::shared_ptr<const void> owner);
  ~MappedFile();
  MappedFile(const MappedFile&) = delete;
  MappedFile& operator=(const MappedFile&) = delete;

  std::span<const std::byte> bytes() const { return {static_cast<const std::byte*>(base_), size_}; }
  // Lets the pages wholly inside [offset, offset + length) go from this process's memory (they are
  // read from the file again if touched): after a pass over them that will not come back soon.
  void release(size_t offset, size_t length) const;
  // The file mapped (empty for borrowed bytes): what a cache of something derived from these bytes
  // keys on.
  const std::filesystem::path& path() const { return path_; }

  // The file of the live mapping that holds `address`, or null when no mapping made by open() does.
  // Async-signal-safe (a fixed table read with atomics: no lock, no allocation), for a SIGBUS
  // handler: a mapped file truncated under us faults on its next touch of a page past the new end
  // (tools/interfero/fault_signals.cpp). The name is the path open() was given, cut to 1023 bytes;
  // past 64 live mappings at once a mapping is not listed (its fault then stays the default's).
  static const char* path_at(const void* address) noexcept;

 private:
  MappedFile() = default;
  void* base_ = nullptr;
  size_t size_ = 0;
  std::filesystem::path path_;
  int slot_ = -1;  // its entry in the table path_at reads, or -1 (borrowed, empty, or the table full)
  std::shared_ptr<const void> owner_;  // borrowed bytes: their owner (nothing is unmapped)
};

}  // namespace interfero
