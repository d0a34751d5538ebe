#include <interfero/core/mapped_file.hpp>

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <csignal>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <string>

#include <fmt/format.h>

namespace interfero {

namespace {

// The live mappings, for MappedFile::path_at, which a signal handler calls: a fixed table (no
// allocation; constant-initialised, so usable before main and after exit) whose entries are claimed
// and given back with atomics, never a lock (a handler interrupting the thread that holds a lock
// would wait for ever). 64 entries: a render maps its volume's file and perhaps a decode cache or
// a pyramid level, never dozens; 1 KiB names are enough to find the file.
constexpr int kSlots = 64;
constexpr size_t kNameBytes = 1024;
enum : int { kFree = 0, kBusy = 1, kLive = 2 };
struct Slot {
  std::atomic<int> state{kFree};
  std::atomic<uintptr_t> lo{0}, hi{0};  // the mapping's bytes [lo, hi)
  char name[kNameBytes] = {};
};
Slot g_slots[kSlots];

int register_mapping(const void* base, size_t size, const std::string& name) {
  for (int i = 0; i < kSlots; ++i) {
    int expected = kFree;
    if (!g_slots[i].state.compare_exchange_strong(expected, kBusy, std::memory_order_acquire)) continue;
    Slot& s = g_slots[i];
    const size_t n = std::min(name.size(), kNameBytes - 1);
    std::memcpy(s.name, name.data(), n);
    s.name[n] = '\0';
    s.lo.store(reinterpret_cast<uintptr_t>(base), std::memory_order_relaxed);
    s.hi.store(reinterpret_cast<uintptr_t>(base) + size, std::memory_order_relaxed);
    s.state.store(kLive, std::memory_order_release);
    return i;
  }
  return -1;
}

void unregister_mapping(int slot) {
  if (slot < 0) return;
  Slot& s = g_slots[slot];
  s.state.store(kBusy, std::memory_order_release);
  s.lo.store(0, std::memory_order_relaxed);
  s.hi.store(0, std::memory_order_relaxed);
  s.state.store(kFree, std::memory_order_release);
}

// Tests only: INTERFERO_TEST_STOP_AFTER_MAPPING=FILE stops the process (SIGSTOP) once FILE is
// mapped, before anything reads it, so that a test can change the file at that point and continue
// it (SIGCONT): the truncated-file test is then certain, not a race against the reader.
void stop_if_asked(const std::filesystem::path& file) {
  const char* which = std::getenv("INTERFERO_TEST_STOP_AFTER_MAPPING");
  std::error_code ec;
  if (which && *which && std::filesystem::equivalent(file, which, ec)) std::raise(SIGSTOP);
}

}  // namespace

const char* MappedFile::path_at(const void* address) noexcept {
  const auto a = reinterpret_cast<uintptr_t>(address);
  for (Slot& s : g_slots) {
    if (s.state.load(std::memory_order_acquire) != kLive) continue;
    if (a >= s.lo.load(std::memory_order_relaxed) && a < s.hi.load(std::memory_order_relaxed)) return s.name;
  }
  return nullptr;
}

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
    m->slot_ = register_mapping(p, m->size_, file.string());
    // (read ahead of a pass that walks it in order: fewer and larger reads)
    madvise(p, m->size_, MADV_SEQUENTIAL);
  }
  ::close(fd);  // (the mapping keeps the file)
  stop_if_asked(file);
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
  unregister_mapping(slot_);
  if (base_ && !owner_) munmap(base_, size_);
}

void MappedFile::release(size_t offset, size_t length) const {
  if (!base_ || offset >= size_ || owner_) return;
  const size_t page = size_t(sysconf(_SC_PAGESIZE));
  const size_t lo = (offset + page - 1) / page * page, hi = std::min(offset + length, size_) / page * page;
  if (hi > lo) madvise(static_cast<char*>(base_) + lo, hi - lo, MADV_DONTNEED);
}

}  // namespace interfero
