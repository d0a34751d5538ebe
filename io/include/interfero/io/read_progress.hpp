#pragma once
// How far a volume's reading has come, for a progress bar drawn by another thread while a large file
// loads (the viewer). Counts bytes read from disk; the reader adds each file's size to `total`
// before it starts on it, so `done / total` only reaches 1 when the last byte is in.
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <istream>

namespace interfero::io {

struct ReadProgress {
  std::atomic<uint64_t> done{0};   // bytes read so far
  std::atomic<uint64_t> total{0};  // bytes this open reads (grows as it finds files to read)
  // Set by the one who asked for the read (a viewer closed while loading): the read stops at its
  // next piece and the open fails with "cancelled".
  std::atomic<bool> cancelled{false};
};

// Reads `n` bytes into `dst` in 16 MiB pieces, counting each in `progress` (may be null). Returns
// how many bytes were read (less than `n` at the end of the stream).
uint64_t read_counted(std::istream& in, std::byte* dst, uint64_t n, ReadProgress* progress);

}  // namespace interfero::io
