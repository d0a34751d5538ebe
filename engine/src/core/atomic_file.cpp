#include <interfero/core/atomic_file.hpp>

#include <fcntl.h>
#include <signal.h>
#include <sys/file.h>
#include <sys/random.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <cctype>
#include <cerrno>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <string>
#include <thread>

namespace interfero {

namespace fs = std::filesystem;

namespace {

// The live temporaries' names, for a signal handler: fixed storage, no allocation, each slot
// claimed by a compare-and-swap (0 free, 1 being filled, 2 live).
struct Slot {
  std::atomic<int> state{0};
  char path[4096];
};
constexpr int kSlots = 64;
Slot g_slots[kSlots];

int claim_slot(const std::string& path) {
  if (path.size() >= sizeof(Slot::path)) return -1;
  for (int i = 0; i < kSlots; ++i) {
    int expected = 0;
    if (g_slots[i].state.compare_exchange_strong(expected, 1)) {
      std::memcpy(g_slots[i].path, path.c_str(), path.size() + 1);
      g_slots[i].state.store(2);
      return i;
    }
  }
  return -1;  // (more than 64 at once: this one is reclaimed at a later open instead)
}

void release_slot(int i) {
  if (i >= 0) g_slots[i].state.store(0);
}

}  // namespace

void remove_live_temporaries() noexcept;

namespace {

extern "C" void remove_temporaries_and_reraise(int sig) {
  remove_live_temporaries();
  ::signal(sig, SIG_DFL);
  ::raise(sig);
}

std::string errno_text(int e) { return std::strerror(e); }

uint64_t random64() {
  uint64_t r = 0;
  if (::getrandom(&r, sizeof r, 0) != ssize_t(sizeof r))
    r = uint64_t(std::chrono::steady_clock::now().time_since_epoch().count()) * 0x9E3779B97F4A7C15ull;
  return r;
}

bool ends_with(std::string_view s, std::string_view tail) {
  return s.size() >= tail.size() && s.substr(s.size() - tail.size()) == tail;
}

}  // namespace

bool is_temporary_name(std::string_view n) {
  // "<name>.<pid>.<16 hex>.part" or ".new"
  const std::string_view tail = ends_with(n, ".part") ? ".part" : ends_with(n, ".new") ? ".new" : "";
  if (tail.empty()) return false;
  n.remove_suffix(tail.size());
  if (n.size() < 18 || n[n.size() - 17] != '.') return false;
  for (char c : n.substr(n.size() - 16))
    if (!std::isxdigit(static_cast<unsigned char>(c))) return false;
  n.remove_suffix(17);
  const size_t dot = n.rfind('.');
  if (dot == std::string_view::npos || dot + 1 == n.size()) return false;
  for (char c : n.substr(dot + 1))
    if (!std::isdigit(static_cast<unsigned char>(c))) return false;
  return true;
}

bool temporary_in_use(const fs::path& temporary) {
  const int fd = ::open(temporary.c_str(), O_RDONLY | O_CLOEXEC | O_NOFOLLOW);
  if (fd < 0) return false;
  const bool locked = ::flock(fd, LOCK_EX | LOCK_NB) != 0 && errno == EWOULDBLOCK;
  ::close(fd);
  return locked;
}

uint64_t reclaim_orphans(const fs::path& dir) {
  std::error_code ec;
  uint64_t freed = 0;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    const std::string name = e.path().filename().string();
    if (!is_temporary_name(name)) continue;
    const int fd = ::open(e.path().c_str(), O_RDONLY | O_CLOEXEC | O_NOFOLLOW);
    if (fd < 0) continue;
    struct stat st {};
    // Holding the lock: no process writes it. A staging name is left alone for its first minute
    // (its writer may be between open and flock).
    if (::flock(fd, LOCK_EX | LOCK_NB) == 0 && ::fstat(fd, &st) == 0) {
      const bool staging = ends_with(name, ".new");
      const bool young = std::time(nullptr) - st.st_mtime < 60;
      if (!(staging && young) && ::unlink(e.path().c_str()) == 0) freed += uint64_t(st.st_size);
    }
    ::close(fd);
  }
  return freed;
}

Result<AtomicFile> AtomicFile::create(const fs::path& target) {
  const fs::path dir = target.has_parent_path() ? target.parent_path() : fs::path(".");
  reclaim_orphans(dir);
  const std::string stem = fmt::format("{}.{}.{:016x}", target.filename().string(), ::getpid(), random64());
  const fs::path staging = dir / (stem + ".new");
  const int fd = ::open(staging.c_str(), O_RDWR | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
  if (fd < 0) return input_error(fmt::format("{}: cannot be written ({})", target.string(), errno_text(errno)));
  if (::flock(fd, LOCK_EX) != 0) {
    const int e = errno;
    ::unlink(staging.c_str());
    ::close(fd);
    return input_error(fmt::format("{}: cannot be written (locking its temporary: {})", target.string(), errno_text(e)));
  }
  AtomicFile f;
  f.target_ = target;
  f.temp_ = dir / (stem + ".part");
  f.fd_ = fd;
  if (::rename(staging.c_str(), f.temp_.c_str()) != 0) {
    const int e = errno;
    ::unlink(staging.c_str());
    f.temp_.clear();
    return input_error(fmt::format("{}: cannot be written ({})", target.string(), errno_text(e)));
  }
  f.slot_ = claim_slot(f.temp_.string());
  return f;
}

AtomicFile::AtomicFile(AtomicFile&& o) noexcept
    : target_(std::move(o.target_)), temp_(std::move(o.temp_)), fd_(o.fd_), slot_(o.slot_) {
  o.fd_ = -1;
  o.slot_ = -1;
  o.temp_.clear();
}

AtomicFile& AtomicFile::operator=(AtomicFile&& o) noexcept {
  if (this != &o) {
    abandon();
    target_ = std::move(o.target_);
    temp_ = std::move(o.temp_);
    fd_ = o.fd_;
    slot_ = o.slot_;
    o.fd_ = -1;
    o.slot_ = -1;
    o.temp_.clear();
  }
  return *this;
}

AtomicFile::~AtomicFile() { abandon(); }

void AtomicFile::abandon() {
  if (!temp_.empty()) ::unlink(temp_.c_str());
  release_slot(slot_);
  slot_ = -1;
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
  temp_.clear();
}

Status AtomicFile::write(std::span<const std::byte> bytes) {
  IFO_CHECK(fd_ >= 0, "{}: written after it was committed or abandoned", target_.string());
  const std::byte* p = bytes.data();
  size_t left = bytes.size();
  while (left > 0) {
    const ssize_t n = ::write(fd_, p, left);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return input_error(fmt::format("{}: cannot be written ({})", target_.string(), errno_text(n < 0 ? errno : ENOSPC)));
    p += n;
    left -= size_t(n);
  }
  return Ok{};
}

Status AtomicFile::commit() {
  IFO_CHECK(fd_ >= 0, "{}: committed twice", target_.string());
  if (::fsync(fd_) != 0) {
    const int e = errno;
    abandon();
    return input_error(fmt::format("{}: cannot be written ({})", target_.string(), errno_text(e)));
  }
  if (const char* d = std::getenv("INTERFERO_TEST_COMMIT_DELAY_MS"); d && *d)
    std::this_thread::sleep_for(std::chrono::milliseconds(std::atoi(d)));
  if (::rename(temp_.c_str(), target_.c_str()) != 0) {
    const int e = errno;  // (the rename's own reason, before anything else can change errno)
    abandon();
    return input_error(fmt::format("{}: cannot be written (renaming its temporary: {})", target_.string(), errno_text(e)));
  }
  temp_.clear();
  release_slot(slot_);
  slot_ = -1;
  // The rename itself made durable: the folder's entry.
  const fs::path dir = target_.has_parent_path() ? target_.parent_path() : fs::path(".");
  if (const int dfd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC); dfd >= 0) {
    ::fsync(dfd);
    ::close(dfd);
  }
  ::close(fd_);
  fd_ = -1;
  return Ok{};
}

Status write_file_atomically(const fs::path& target, std::string_view text) {
  IFO_TRY(f, AtomicFile::create(target));
  IFO_TRY_STATUS(f.write(text));
  return f.commit();
}

void remove_live_temporaries() noexcept {
  for (auto& s : g_slots)
    if (s.state.load() == 2) ::unlink(s.path);
}

void remove_temporaries_on_signals() {
  struct sigaction sa {};
  sa.sa_handler = remove_temporaries_and_reraise;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = SA_RESETHAND;
  ::sigaction(SIGINT, &sa, nullptr);
  ::sigaction(SIGTERM, &sa, nullptr);
}

}  // namespace interfero
