#pragma once
// The one way Interfero writes a file (images, NRRD, movies, scene files, the decode cache and its
// statistics, the benchmark's specimens): into a temporary of its own beside the target, then
// fsync and rename over it, so a reader of the target sees the old file or the whole new one and
// never half of either, and two writers of one folder (or of one file) never write into each
// other's temporary.
//
// A temporary is named "<target name>.<pid>.<16 hex>.part", created exclusively (O_EXCL) and locked
// (flock, LOCK_EX) for as long as its writer lives. That lock tells a live writer's temporary from a
// dead one's (a pid is reused; a lock dies with its process, kill -9 included): creating a
// temporary reclaims, in the same folder, every temporary no process holds locked
// (reclaim_orphans). The lock is taken on a staging name ("….new") before the file gets its ".part"
// name, so no reclaimer ever sees a ".part" that is not yet locked.
//
// SIGINT and SIGTERM: remove_temporaries_on_signals() (the command-line tool calls it; the Python
// module installs no handlers) removes this process's live temporaries before the signal's default
// action ends it.
#include <cstddef>
#include <filesystem>
#include <span>
#include <string_view>

#include <interfero/core/error.hpp>

namespace interfero {

class AtomicFile {
 public:
  // A new temporary for `target` (its folder must exist). An input error names the target and
  // the system's reason.
  static Result<AtomicFile> create(const std::filesystem::path& target);
  AtomicFile(AtomicFile&& other) noexcept;
  AtomicFile& operator=(AtomicFile&& other) noexcept;
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;
  // Not committed: the temporary is removed (the target is untouched).
  ~AtomicFile();

  const std::filesystem::path& target() const { return target_; }
  // For libraries that open files by name (OpenEXR, libavformat): they open this same inode, whose
  // lock this object's descriptor holds.
  const std::filesystem::path& temporary() const { return temp_; }
  int fd() const { return fd_; }

  // All of `bytes` at the current offset (partial writes continued; EINTR retried). An error names
  // the target and the reason ("File too large", "No space left on device").
  Status write(std::span<const std::byte> bytes);
  Status write(std::string_view text) { return write(std::as_bytes(std::span(text.data(), text.size()))); }
  // fsync, rename onto the target, fsync the folder. Its error is the rename's own (or fsync's).
  // INTERFERO_TEST_COMMIT_DELAY_MS (tests only) sleeps that long before the rename, so that a
  // test of concurrent writers makes their windows overlap for certain.
  Status commit();
  // Removes the temporary now (what the destructor does when not committed).
  void abandon();

 private:
  AtomicFile() = default;
  std::filesystem::path target_, temp_;
  int fd_ = -1;
  int slot_ = -1;  // this temporary's entry in the signal handler's table, or -1
};

// `text` as the whole new content of `target`, through an AtomicFile.
Status write_file_atomically(const std::filesystem::path& target, std::string_view text);

// Whether a file name is one of AtomicFile's temporaries (".part" or its staging ".new").
bool is_temporary_name(std::string_view filename);
// Whether a live process holds this temporary (its writer is still writing): never remove it then.
bool temporary_in_use(const std::filesystem::path& temporary);
// Removes the temporaries in `dir` whose writers are gone; returns how many bytes that freed.
uint64_t reclaim_orphans(const std::filesystem::path& dir);

// Removes this process's live temporaries (async-signal-safe: unlink(2) over a fixed table), for a
// handler that ends the process (SIGBUS on a truncated mapping).
void remove_live_temporaries() noexcept;

// Installs SIGINT and SIGTERM handlers that remove this process's live temporaries, then let the
// signal end the process as it would have.
void remove_temporaries_on_signals();

}  // namespace interfero
