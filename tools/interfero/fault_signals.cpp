#include "fault_signals.hpp"

#include <interfero/core/atomic_file.hpp>
#include <interfero/core/mapped_file.hpp>

#include <signal.h>
#include <unistd.h>

#include <cstring>

namespace interfero::tool {

namespace {

// write(2) until done or it fails: all a signal handler may use to report.
void write_all(const char* s) {
  size_t n = std::strlen(s);
  while (n > 0) {
    const ssize_t w = ::write(STDERR_FILENO, s, n);
    if (w <= 0) return;
    s += w, n -= size_t(w);
  }
}

void on_sigbus(int sig, siginfo_t* info, void*) {
  // (si_code > 0: the kernel's, so si_addr is the faulting address; kill(2) and raise(3) give <= 0)
  const char* file = info && info->si_code > 0 ? MappedFile::path_at(info->si_addr) : nullptr;
  if (file) {
    remove_live_temporaries();  // (a decode of that file into the cache leaves no temporary)
    write_all("error: ");
    write_all(file);
    write_all(" changed while it was being read\n");
    _exit(1);
  }
  // Not ours: the default action, re-raised (blocked until this handler returns; a fault's
  // instruction would also fault again).
  struct sigaction dfl{};
  dfl.sa_handler = SIG_DFL;
  sigemptyset(&dfl.sa_mask);
  sigaction(sig, &dfl, nullptr);
  raise(sig);
}

}  // namespace

void install_fault_signals() {
  struct sigaction sa{};
  sa.sa_sigaction = on_sigbus;
  sa.sa_flags = SA_SIGINFO;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGBUS, &sa, nullptr);
}

}  // namespace interfero::tool
