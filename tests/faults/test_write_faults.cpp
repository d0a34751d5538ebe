// Fault injection through the command-line tool: renders sharing an --out folder, a full disk (a
// file-size limit standing in for it: RLIMIT_FSIZE with SIGXFSZ ignored, so no mount is needed),
// kill -9 and SIGINT in the middle of a decode, `cache --clear` beside a running decode, and raw
// data in the other byte order under a host-memory budget.
#include "test_support.hpp"

#include <interfero/core/atomic_file.hpp>
#include <interfero/io/image_io.hpp>

#include <fcntl.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>
#include <thread>

namespace fs = std::filesystem;
using namespace interfero;

namespace {

using test::slurp;

int exit_code(int status) { return WIFEXITED(status) ? WEXITSTATUS(status) : -1; }

// `env` (assignments) before the binary; output to `log`.
int run(const std::string& args, const fs::path& log, const std::string& env = "") {
  return exit_code(std::system((env + " " + std::string(INTERFERO_BIN) + " " + args + " >" + log.string() + " 2>&1").c_str()));
}

size_t temporaries_in(const fs::path& dir) {
  size_t n = 0;
  std::error_code ec;
  for (const auto& e : fs::recursive_directory_iterator(dir, ec)) n += is_temporary_name(e.path().filename().string());
  return n;
}

std::vector<float> exr_values(const fs::path& file) {
  auto img = io::read_exr(file).take();
  std::vector<float> all;
  for (const auto& [name, values] : img.channels) all.insert(all.end(), values.begin(), values.end());
  return all;
}

// A 256 MB (or `mb`) float32 volume in big-endian byte order, raw with its sidecar: not usable as it
// lies, so a budget below its size decodes it through the cache.
void write_big_endian_raw(const fs::path& file, int nz) {
  const int nx = 512, ny = 512;
  std::ofstream f(file, std::ios::binary);
  std::vector<uint32_t> slice(size_t(nx) * ny);
  for (int z = 0; z < nz; ++z) {
    for (int y = 0; y < ny; ++y)
      for (int x = 0; x < nx; ++x) {
        const float dx = float(x - nx / 2), dy = float(y - ny / 2), dz = float(z - nz / 2) * float(nx) / float(nz);
        const float v = dx * dx + dy * dy + dz * dz < float(nx * nx) / 9 ? 1.0f : 0.0f;
        uint32_t u;
        std::memcpy(&u, &v, 4);
        slice[size_t(y) * nx + x] = __builtin_bswap32(u);
      }
    f.write(reinterpret_cast<const char*>(slice.data()), std::streamsize(slice.size() * 4));
  }
  std::ofstream(file.string() + ".json") << fmt::format(R"({{"dims": [{}, {}, {}], "type": "float32", "endian": "big"}})", nx, ny, nz);
}

// Starts the binary in the background; returns its pid.
pid_t spawn(const std::vector<std::string>& args, const fs::path& log, const std::vector<std::string>& env) {
  const pid_t pid = ::fork();
  if (pid == 0) {
    for (const auto& e : env) ::putenv(const_cast<char*>(e.c_str()));
    const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    ::dup2(fd, 1);
    ::dup2(fd, 2);
    std::vector<char*> argv{const_cast<char*>(INTERFERO_BIN)};
    for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    ::execv(INTERFERO_BIN, argv.data());
    ::_exit(127);
  }
  return pid;
}

// Waits until `dir` holds one of AtomicFile's temporaries (the decode has begun), at most 60 s.
bool wait_for_temporary(const fs::path& dir, pid_t pid) {
  for (int i = 0; i < 6000; ++i) {
    if (temporaries_in(dir) > 0) return true;
    int status;
    if (::waitpid(pid, &status, WNOHANG) == pid) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return false;
}

}  // namespace

TEST_CASE("faults: four renders into one --out folder leave every file whole", "[faults][gpu]") {
  const fs::path dir = test::scratch_dir("faults_shared_out");
  const std::vector<std::string> sizes = {"96x72", "100x76", "104x80", "108x84"};
  // Each size alone first: what a whole file of each holds.
  std::vector<std::vector<float>> lone;
  for (const auto& s : sizes) {
    const fs::path out = dir / ("lone-" + s);
    REQUIRE(run("render --mode dvr --size " + s + " --out " + out.string(), dir / ("lone-" + s + ".log")) == 0);
    lone.push_back(exr_values(out / "dvr.exr"));
  }
  // Then all four at once into one folder, each holding its finished temporary 400 ms before the
  // rename (INTERFERO_TEST_COMMIT_DELAY_MS): their windows overlap for certain. (With one shared
  // temporary name, a writer's open truncated another's file inside that window.)
  const fs::path shared = dir / "shared";
  std::vector<pid_t> pids;
  for (const auto& s : sizes)
    pids.push_back(spawn({"render", "--mode", "dvr", "--size", s, "--out", shared.string()}, dir / ("shared-" + s + ".log"),
                         {"INTERFERO_TEST_COMMIT_DELAY_MS=400"}));
  for (size_t i = 0; i < pids.size(); ++i) {
    int status = 0;
    ::waitpid(pids[i], &status, 0);
    INFO(slurp(dir / ("shared-" + sizes[i] + ".log")));
    CHECK(exit_code(status) == 0);
  }
  // Whole, and one of the lone runs' files (the last rename wins).
  const auto exr = io::read_exr(shared / "dvr.exr");
  REQUIRE(exr.ok());
  const auto values = exr_values(shared / "dvr.exr");
  bool one_of = false;
  for (const auto& l : lone) one_of = one_of || l == values;
  CHECK(one_of);
  CHECK(io::read_png(shared / "dvr.png").ok());
  CHECK(temporaries_in(shared) == 0);
}

TEST_CASE("faults: a full disk while writing the images is one error line, exit 1, nothing left", "[faults][gpu]") {
  const fs::path dir = test::scratch_dir("faults_full_disk");
  const fs::path out = dir / "out";
  fs::create_directories(out);
  // The EXR is written first; turntable frames are PNGs only (libpng's failure path).
  std::string extra, first;
  SECTION("the EXR") {
    first = "dvr.exr";
    CHECK(extra.empty());
  }
  SECTION("a PNG") {
    extra = " --turntable 2";
    first = "dvr-000.png";
    CHECK_FALSE(extra.empty());
  }
  // 4 blocks of 512 bytes (dash's unit): every image of 160x120 is larger. The log goes through a
  // pipe, which the limit does not touch; pipefail gives the render's exit status.
  std::ofstream(dir / "run.sh") << "trap '' XFSZ\n(ulimit -f 4; exec " << INTERFERO_BIN << " render --mode dvr --size 160x120 --out "
                                << out.string() << extra << ") 2>&1 | cat >" << (dir / "log").string() << "\n";
  const int status = std::system(("bash -o pipefail " + (dir / "run.sh").string()).c_str());
  const std::string log = slurp(dir / "log");
  INFO(log);
  CHECK(exit_code(status) == 1);
  size_t errors = 0;
  for (size_t at = log.find("error"); at != std::string::npos; at = log.find("error", at + 1)) ++errors;
  CHECK(errors == 1);
  CHECK_THAT(log, Catch::Contains("File too large"));
  CHECK_THAT(log, Catch::Contains(first));
  CHECK(temporaries_in(out) == 0);
  CHECK(fs::is_empty(out));
}

TEST_CASE("faults: kill -9 and SIGINT in the middle of a decode leave no temporary after the next run", "[faults][gpu]") {
  const fs::path dir = test::scratch_dir("faults_killed_decode");
  const fs::path cache = dir / "xdg" / "interfero";
  write_big_endian_raw(dir / "be.raw", 64);  // 64 MB
  const std::vector<std::string> args = {"render", "--volume", (dir / "be.raw").string(), "--host-memory", "16",
                                         "--mode", "dvr", "--size", "64x48", "--out", (dir / "out").string()};
  const std::vector<std::string> env = {"XDG_CACHE_HOME=" + (dir / "xdg").string(), "INTERFERO_TEST_COMMIT_DELAY_MS=3000"};
  fs::create_directories(cache);

  SECTION("kill -9: the orphan is reclaimed by the next run") {
    const pid_t pid = spawn(args, dir / "killed.log", env);
    REQUIRE(wait_for_temporary(cache, pid));
    ::kill(pid, SIGKILL);
    int status = 0;
    ::waitpid(pid, &status, 0);
    CHECK(temporaries_in(cache) >= 1);  // (left by a dead writer: the voxels', perhaps their sum's)
  }
  SECTION("SIGINT: the process removes its own temporary") {
    const pid_t pid = spawn(args, dir / "interrupted.log", env);
    REQUIRE(wait_for_temporary(cache, pid));
    ::kill(pid, SIGINT);
    int status = 0;
    ::waitpid(pid, &status, 0);
    CHECK(WIFSIGNALED(status));
    CHECK(temporaries_in(cache) == 0);
  }
  SECTION("cache --clear beside a running decode keeps its temporary, and the render succeeds") {
    const pid_t pid = spawn(args, dir / "running.log", env);
    REQUIRE(wait_for_temporary(cache, pid));
    CHECK(run("cache --clear", dir / "clear.log", "XDG_CACHE_HOME=" + (dir / "xdg").string()) == 0);
    CHECK_THAT(slurp(dir / "clear.log"), Catch::Contains("being written by a running process kept"));
    int status = 0;
    ::waitpid(pid, &status, 0);
    INFO(slurp(dir / "running.log"));
    CHECK(exit_code(status) == 0);
  }
  // The next run: whole, and nothing orphaned.
  CHECK(run("render --volume " + (dir / "be.raw").string() + " --host-memory 16 --mode dvr --size 64x48 --out " +
                (dir / "out").string(),
            dir / "next.log", "XDG_CACHE_HOME=" + (dir / "xdg").string()) == 0);
  CHECK(temporaries_in(cache) == 0);
}

namespace {

// The peak resident set (MiB) of one run of the binary, its own (wait4), not the test process's
// other children's.
double peak_mib(const std::vector<std::string>& args, const fs::path& log, const std::vector<std::string>& env, int* code) {
  const pid_t pid = spawn(args, log, env);
  int status = 0;
  struct rusage ru {};
  ::wait4(pid, &status, 0, &ru);
  *code = exit_code(status);
  return double(ru.ru_maxrss) / 1024.0;
}

std::vector<std::string> render_args(const fs::path& volume, const std::string& budget_mb, const fs::path& out) {
  return {"render", "--volume", volume.string(), "--host-memory", budget_mb, "--mode", "dvr", "--size", "64x48", "--out", out.string()};
}

// The same voxels in the native byte order: used in place (mapped), nothing decoded.
void write_native_copy(const fs::path& be, const fs::path& le) {
  std::ifstream in(be, std::ios::binary);
  std::ofstream out(le, std::ios::binary);
  std::vector<uint32_t> buf(1 << 20);
  while (in.read(reinterpret_cast<char*>(buf.data()), std::streamsize(buf.size() * 4)) || in.gcount() > 0) {
    const size_t n = size_t(in.gcount()) / 4;
    for (size_t i = 0; i < n; ++i) buf[i] = __builtin_bswap32(buf[i]);
    out.write(reinterpret_cast<const char*>(buf.data()), std::streamsize(n * 4));
  }
  std::ifstream side(be.string() + ".json");
  std::string text((std::istreambuf_iterator<char>(side)), std::istreambuf_iterator<char>());
  text.replace(text.find("\"big\""), 5, "\"little\"");
  std::ofstream(le.string() + ".json") << text;
}

// The peak of the same render of a 16^3 volume: what the process holds without a large volume
// (lavapipe, its compiled pipelines, the modes).
double baseline_mib(const fs::path& dir, const std::string& budget_mb, const std::vector<std::string>& env) {
  std::vector<float> v(16 * 16 * 16, 0.0f);
  for (int i = 0; i < 16 * 16 * 16; ++i) v[size_t(i)] = (i % 16 > 4 && i % 16 < 12) ? 1.0f : 0.0f;
  std::ofstream(dir / "tiny.raw", std::ios::binary).write(reinterpret_cast<const char*>(v.data()), std::streamsize(v.size() * 4));
  std::ofstream(dir / "tiny.raw.json") << R"({"dims": [16, 16, 16], "type": "float32"})";
  int code = -1;
  const double mib = peak_mib(render_args(dir / "tiny.raw", budget_mb, dir / "tiny"), dir / "tiny.log", env, &code);
  CHECK(code == 0);
  return mib;
}

}  // namespace

// The issue asked for a peak of at most 128 MB. The process itself holds more than that here:
// 161-162 MB for a 16^3 volume with the same options (lavapipe's LLVM, its compiled pipelines, the
// modes), so the absolute bound cannot be met by the reader, and is not asserted. What the reader
// owes, and what is asserted: the decode of 256 MB adds no more than twice the budget to that
// baseline (measured: +9-10 MB; read into memory, as before the fix: +256 MB and more), and the
// picture is that of the same voxels mapped in place.
TEST_CASE("faults: big-endian raw data under --host-memory 16 decodes through the cache in bounded memory", "[faults][gpu]") {
  const fs::path dir = test::scratch_dir("faults_raw_budget");
  write_big_endian_raw(dir / "be.raw", 256);  // 256 MB of voxels
  const std::vector<std::string> env = {"XDG_CACHE_HOME=" + (dir / "xdg").string()};
  const double base = baseline_mib(dir, "16", env);
  int code = -1;
  const double peak = peak_mib(render_args(dir / "be.raw", "16", dir / "out"), dir / "log", env, &code);
  INFO(slurp(dir / "log"));
  INFO("peak resident " << peak << " MiB; the same render of a 16^3 volume " << base << " MiB");
  REQUIRE(code == 0);
  CHECK_THAT(slurp(dir / "log"), Catch::Contains("decoded once into"));
  CHECK(peak <= base + 32);
  // The image equals that of the same voxels in the native order, mapped in place.
  write_native_copy(dir / "be.raw", dir / "le.raw");
  REQUIRE(run("render --volume " + (dir / "le.raw").string() + " --host-memory 16 --mode dvr --size 64x48 --out " +
                  (dir / "native").string(),
              dir / "log2", env[0]) == 0);
  CHECK(exr_values(dir / "out" / "dvr.exr") == exr_values(dir / "native" / "dvr.exr"));
}

TEST_CASE("faults: the 1 GiB big-endian raw under --host-memory 64", "[.slow][faults]") {
  const fs::path dir = test::scratch_dir("faults_raw_budget_1g");
  write_big_endian_raw(dir / "be.raw", 1024);
  const std::vector<std::string> env = {"XDG_CACHE_HOME=" + (dir / "xdg").string()};
  const double base = baseline_mib(dir, "64", env);
  int code = -1;
  const double peak = peak_mib(render_args(dir / "be.raw", "64", dir / "out"), dir / "log", env, &code);
  INFO(slurp(dir / "log"));
  INFO("peak resident " << peak << " MiB; the same render of a 16^3 volume " << base << " MiB");
  REQUIRE(code == 0);
  // (measured 205 MB against a baseline of about 162: before the fix, 2.14 GB and a refusal)
  CHECK(peak <= base + 128);
}

TEST_CASE("faults: cache --verify finds a changed byte the sampled check may miss, and removes the file", "[faults][gpu]") {
  const fs::path dir = test::scratch_dir("faults_verify");
  write_big_endian_raw(dir / "be.raw", 64);  // 64 MB: 256 blocks, 16 sampled at an open
  const std::string env = "XDG_CACHE_HOME=" + (dir / "xdg").string();
  REQUIRE(run("render --volume " + (dir / "be.raw").string() + " --host-memory 16 --mode dvr --size 32x24 --out " +
                  (dir / "out").string(),
              dir / "log", env) == 0);
  CHECK(run("cache --verify", dir / "verify1.log", env) == 0);
  CHECK_THAT(slurp(dir / "verify1.log"), Catch::Contains("1 decoded files checked") && Catch::Contains("0 did not match"));
  fs::path voxels;
  for (const auto& e : fs::directory_iterator(dir / "xdg" / "interfero"))
    if (e.path().extension() == ".voxels") voxels = e.path();
  REQUIRE(!voxels.empty());
  {
    // One byte of block 100 (of 256).
    std::fstream f(voxels, std::ios::binary | std::ios::in | std::ios::out);
    f.seekp(std::streamoff(100) * (256 << 10) + 12345);
    f.put('\x7f');
  }
  CHECK(run("cache --verify", dir / "verify2.log", env) == 0);
  CHECK_THAT(slurp(dir / "verify2.log"), Catch::Contains("block 100 of 256") && Catch::Contains("1 did not match"));
  CHECK_FALSE(fs::exists(voxels));
}
