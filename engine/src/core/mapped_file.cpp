#include <interfero/core/mapped_file.hpp>

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>

#include <fmt/format.h>

namespace interfero {

Result<std::shared_ptr<const MappedFile>> MappedFile::open(const std::filesystem::path& file) {
  const int fd = ::open(file.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return input_error(fmt::format("{}: cannot be opened ({})", file.string(), std::strerror(errno)));
  struct stat st{};
  if (fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
    ::close(fd);
    return input_error(fmt::format("{}: not a regular file", file.string()));
  }
  std::shared_ptr<MappedFile> m(new MappedFile());
  m->size_ = size_t(st.st_size);
  m->path_ = file;
  if (m->size_ > 0) {
    void* p = mmap(nullptr, m->size_, PROT_READ, MAP_PRIVATE, fd, 0);
    if (p == MAP_FAILED) {
      const int e = errno;
      ::close(fd);
      return input_error(fmt::format("{}: cannot be mapped into memory ({})", file.string(), std::strerror(e)));
    }
    m->base_ = p;
    // (read ahead of a pass that walks it in order: fewer and larger reads)
    madvise(p, m->size_, MADV_SEQUENTIAL);
  }
  ::close(fd);  // (the mapping keeps the file)
  return std::shared_ptr<const MappedFile>(std::move(m));
}

std::shared_ptr<const MappedFile> MappedFile::borrow(std::span<const std::byte> bytes, std::shared_ptr<const void> owner) {
  std::shared_ptr<MappedFile> m(new MappedFile());
  m->base_ = const_cast<std::byte*>(bytes.data());
  m->size_ = bytes.size();
  m->owner_ = std::move(owner);
  return m;
}

MappedFile::~MappedFile() {
  if (base_ && !owner_) munmap(base_, size_);
}

void MappedFile::release(size_t offset, size_t length) const {
  if (!base_ || offset >= size_ || owner_) return;
  const size_t page = size_t(sysconf(_SC_PAGESIZE));
  const size_t lo = (offset + page - 1) / page * page, hi = std::min(offset + length, size_) / page * page;
  if (hi > lo) madvise(static_cast<char*>(base_) + lo, hi - lo, MADV_DONTNEED);
}

}  // namespace interfero
