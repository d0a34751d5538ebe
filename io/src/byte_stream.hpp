#pragma once
// A large file's data read front to back, a piece at a time, without holding it: what a slice
// decoder (io/decode_cache.hpp) reads from. Either the bytes of a mapped file as they lie, or a gzip
// (or zlib) stream in one inflated as it is read. Each lets the mapped input's pages go behind it.
// Private to io/.
#include <cstdint>
#include <memory>
#include <string>

#include <zlib.h>

#include <interfero/core/error.hpp>
#include <interfero/core/mapped_file.hpp>

namespace interfero::io::detail {

class ByteStream {
 public:
  virtual ~ByteStream() = default;
  // The next `n` bytes to `out`; an input error naming the file when the data ends before them or is
  // corrupt.
  virtual Status read(std::byte* out, uint64_t n) = 0;
  Status skip(uint64_t n);
};

// The mapping's bytes from `offset` on.
std::unique_ptr<ByteStream> mapped_stream(std::shared_ptr<const MappedFile> file, uint64_t offset, std::string name);
// The gzip or zlib stream (detected from its header) that starts at `offset` in the mapping.
Result<std::unique_ptr<ByteStream>> inflate_stream(std::shared_ptr<const MappedFile> file, uint64_t offset, std::string name);

}  // namespace interfero::io::detail
