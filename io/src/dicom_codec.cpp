#include "dicom_codec.hpp"

#include <gdcmImage.h>
#include <gdcmImageReader.h>
#include <gdcmTrace.h>
#include <spdlog/fmt/fmt.h>

#include <cerrno>
#include <csignal>
#include <cstring>
#include <istream>
#include <optional>
#include <streambuf>

#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>

namespace interfero::io::dicom {

namespace {

// A read-only stream over bytes in memory (GDCM reads from a std::istream).
struct MemBuf : std::streambuf {
  explicit MemBuf(std::span<const std::byte> b) {
    char* p = const_cast<char*>(reinterpret_cast<const char*>(b.data()));
    setg(p, p, p + b.size());
  }
  pos_type seekoff(off_type off, std::ios_base::seekdir dir, std::ios_base::openmode) override {
    char* target = (dir == std::ios_base::beg ? eback() : dir == std::ios_base::cur ? gptr() : egptr()) + off;
    if (target < eback() || target > egptr()) return pos_type(off_type(-1));
    setg(eback(), target, egptr());
    return pos_type(target - eback());
  }
  pos_type seekpos(pos_type pos, std::ios_base::openmode m) override { return seekoff(off_type(pos), std::ios_base::beg, m); }
};

// The pixels of one compressed image, as GDCM decodes them; checked against our header.
Result<Decoded> decode_one(const CodecJob& job) {
  const ImageHeader& h = *job.header;
  MemBuf buf(job.bytes);
  std::istream in(&buf);
  gdcm::ImageReader reader;
  reader.SetStream(in);
  if (!reader.Read()) return input_error(fmt::format("{}: GDCM cannot read a DICOM image from it", job.name));
  const gdcm::Image& im = reader.GetImage();
  const unsigned* d = im.GetDimensions();
  const unsigned nd = im.GetNumberOfDimensions();
  if (!d || nd < 2 || nd > 3 || d[0] != h.cols || d[1] != h.rows || (nd == 3 ? d[2] : 1u) != h.frames)
    return input_error(fmt::format("{}: GDCM decodes another image size than its header gives ({}x{}x{})", job.name, h.cols,
                                   h.rows, h.frames));
  // Compressed pixel data expands at most ~1000:1 (JPEG-LS/RLE of a constant image): a small file
  // claiming a huge image is corrupt.
  const uint64_t length = im.GetBufferLength();
  if (length > uint64_t(job.bytes.size()) * 1100 + (1u << 20))
    return input_error(fmt::format("{}: the header claims {}x{}x{} pixels, more than the file holds", job.name, h.cols,
                                   h.rows, h.frames));
  Decoded out;
  out.pixels.resize(length);
  if (!im.GetBuffer(reinterpret_cast<char*>(out.pixels.data())))
    return input_error(fmt::format("{}: the pixel data cannot be decoded", job.name));
  out.photometric = gdcm::PhotometricInterpretation::GetPIString(im.GetPhotometricInterpretation());
  while (!out.photometric.empty() && (out.photometric.back() == ' ' || out.photometric.back() == '\0'))
    out.photometric.pop_back();
  out.planar = im.GetPlanarConfiguration() == 1;
  return out;
}

bool write_all(int fd, const void* p, size_t n) {
  const char* c = static_cast<const char*>(p);
  while (n > 0) {
    const ssize_t w = ::write(fd, c, n);
    if (w < 0 && errno == EINTR) continue;
    if (w <= 0) return false;
    c += w;
    n -= size_t(w);
  }
  return true;
}
bool read_exact(int fd, void* p, size_t n) {
  char* c = static_cast<char*>(p);
  while (n > 0) {
    const ssize_t r = ::read(fd, c, n);
    if (r < 0 && errno == EINTR) continue;
    if (r <= 0) return false;
    c += r;
    n -= size_t(r);
  }
  return true;
}

// What crosses the pipe for each job: 1 and a record and the pixels, or 0 and the error's text.
struct Record {
  uint64_t pixel_bytes;
  uint32_t planar;
  char photometric[28];
};

[[noreturn]] void decode_in_child(int fd, const std::vector<CodecJob>& jobs) {
  gdcm::Trace::SetWarning(false);
  gdcm::Trace::SetError(false);
  gdcm::Trace::SetDebug(false);
  for (const auto& job : jobs) {
    Result<Decoded> r = input_error("");
    try {
      r = decode_one(job);
    } catch (const std::exception& e) {
      r = input_error(fmt::format("{}: GDCM failed on the file: {}", job.name, e.what()));
    }
    const uint8_t ok = r.ok() ? 1 : 0;
    if (!write_all(fd, &ok, 1)) _exit(3);
    if (!r.ok()) {
      const std::string& m = r.error().message;
      const uint64_t n = m.size();
      write_all(fd, &n, 8);
      write_all(fd, m.data(), m.size());
      _exit(0);
    }
    Record rec{};
    rec.pixel_bytes = r->pixels.size();
    rec.planar = r->planar ? 1 : 0;
    std::strncpy(rec.photometric, r->photometric.c_str(), sizeof rec.photometric - 1);
    if (!write_all(fd, &rec, sizeof rec) || !write_all(fd, r->pixels.data(), r->pixels.size())) _exit(3);
  }
  _exit(0);
}

}  // namespace

Result<std::vector<Decoded>> decode_compressed(const std::vector<CodecJob>& jobs, const std::string& name) {
  if (jobs.empty()) return std::vector<Decoded>{};
  int fds[2];
  if (::pipe(fds) != 0) return internal_error(fmt::format("{}: cannot make a pipe for the DICOM decoder", name));
  const pid_t pid = ::fork();
  if (pid < 0) {
    ::close(fds[0]);
    ::close(fds[1]);
    return internal_error(fmt::format("{}: cannot start the DICOM decoder process", name));
  }
  if (pid == 0) {
    ::close(fds[0]);
    // The child dies of its own faults: the host's handlers (a test framework's, which would report
    // a failure from here) are not run in it.
    for (int sig : {SIGPIPE, SIGABRT, SIGSEGV, SIGBUS, SIGFPE, SIGILL}) std::signal(sig, SIG_DFL);
    // GDCM's assertion text would be a second line beside the one error this reports.
    if (const int null = ::open("/dev/null", O_WRONLY); null >= 0) {
      ::dup2(null, 1);
      ::dup2(null, 2);
    }
    decode_in_child(fds[1], jobs);
  }
  ::close(fds[1]);
  std::vector<Decoded> out;
  std::optional<Error> failure;
  while (out.size() < jobs.size()) {
    uint8_t ok = 0;
    if (!read_exact(fds[0], &ok, 1)) break;
    if (!ok) {
      uint64_t n = 0;
      std::string m;
      if (read_exact(fds[0], &n, 8) && n < (1u << 20)) {
        m.resize(n);
        if (!read_exact(fds[0], m.data(), n)) m.clear();
      }
      failure = input_error(m.empty() ? fmt::format("{}: the DICOM decoder failed", jobs[out.size()].name) : m);
      break;
    }
    Record rec{};
    if (!read_exact(fds[0], &rec, sizeof rec)) break;
    rec.photometric[sizeof rec.photometric - 1] = '\0';
    Decoded d;
    d.photometric = rec.photometric;
    d.planar = rec.planar != 0;
    d.pixels.resize(rec.pixel_bytes);  // (bounded by the child's own check against the file's size)
    if (!read_exact(fds[0], d.pixels.data(), d.pixels.size())) break;
    out.push_back(std::move(d));
  }
  ::close(fds[0]);
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  if (failure) return *failure;
  if (out.size() < jobs.size()) {
    const std::string& which = jobs[out.size()].name;
    if (WIFSIGNALED(status))
      return input_error(fmt::format("{}: GDCM aborted while decoding it (signal {}): the file is damaged", which,
                                     WTERMSIG(status)));
    return input_error(fmt::format("{}: the DICOM decoder stopped (exit code {})", which,
                                   WIFEXITED(status) ? WEXITSTATUS(status) : -1));
  }
  return out;
}

}  // namespace interfero::io::dicom
