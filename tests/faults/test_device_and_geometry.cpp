// Issue 31, items 12-14 through the command-line tool: a frame too large for the device, a mapped
// file truncated while the tool reads it, and geometry a file gets wrong. Each is one `error:` (or
// `warning:`) line and, for bad input, exit status 1: never a raw driver message, a SIGBUS or a
// silently empty image. (The device-free halves: test_geometry_readers.cpp.)
#include "test_support.hpp"

#include <interfero/io/image_io.hpp>

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <fmt/format.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <fstream>
#include <sstream>

extern char** environ;

using namespace interfero;
namespace fs = std::filesystem;

namespace {

using test::slurp;

std::vector<std::string> lines_starting(const std::string& s, const std::string& prefix) {
  std::istringstream in(s);
  std::vector<std::string> out;
  for (std::string line; std::getline(in, line);)
    if (line.rfind(prefix, 0) == 0) out.push_back(line);
  return out;
}

// The tool started with `args` (and `env` added to the environment), its stdout and stderr into
// files of `dir`. The caller waits for it.
pid_t start(const std::vector<std::string>& args, const fs::path& dir, const std::vector<std::string>& env = {}) {
  std::vector<std::string> argv_s{INTERFERO_BIN};
  argv_s.insert(argv_s.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (auto& a : argv_s) argv.push_back(a.data());
  argv.push_back(nullptr);
  std::vector<std::string> env_s = env;
  for (char** e = environ; *e; ++e) env_s.emplace_back(*e);
  std::vector<char*> envp;
  for (auto& e : env_s) envp.push_back(e.data());
  envp.push_back(nullptr);
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, 1, (dir / "stdout").c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_addopen(&fa, 2, (dir / "stderr").c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  pid_t pid = -1;
  const int rc = posix_spawn(&pid, argv[0], &fa, nullptr, argv.data(), envp.data());
  posix_spawn_file_actions_destroy(&fa);
  REQUIRE(rc == 0);
  return pid;
}

struct Run {
  int status = 0;  // waitpid's
  std::string err;
};

Run run(const std::vector<std::string>& args, const std::string& name) {
  const fs::path dir = test::scratch_dir("faults_" + name);
  const pid_t pid = start(args, dir);
  Run r;
  REQUIRE(waitpid(pid, &r.status, 0) == pid);
  r.err = slurp(dir / "stderr");
  return r;
}

bool exited_with(int status, int code) { return WIFEXITED(status) && WEXITSTATUS(status) == code; }

// A float32 volume of n^3 voxels, a ball of 1 in 0, as raw data with a JSON sidecar beside it.
void write_raw_ball(const fs::path& raw, int n, const std::string& spacing = "[1, 1, 1]") {
  std::vector<float> v(size_t(n) * n * n);
  for (int z = 0; z < n; ++z)
    for (int y = 0; y < n; ++y)
      for (int x = 0; x < n; ++x) {
        const double r = std::hypot(x + 0.5 - n / 2.0, y + 0.5 - n / 2.0, z + 0.5 - n / 2.0);
        v[(size_t(z) * n + y) * n + x] = r < n / 3.0 ? 1.0f : 0.0f;
      }
  std::ofstream(raw, std::ios::binary).write(reinterpret_cast<const char*>(v.data()), std::streamsize(v.size() * 4));
  std::ofstream(raw.string() + ".json") << "{\"dims\": [" << n << ", " << n << ", " << n
                                        << "], \"type\": \"float32\", \"spacing\": " << spacing << ", \"unit\": \"um\"}";
}

}  // namespace

TEST_CASE("a frame larger than the device can hold is refused with the limit, exit 1", "[faults][cli][gpu]") {
  // 16384 a side is inside --size's documented range; on lavapipe one RGBA float image of it
  // (4 GiB) is more than one allocation may be (2 GiB): it used to exit 2 with vkAllocateMemory's
  // message and a source path.
  const fs::path out = test::scratch_dir("faults_huge_frame_out");
  Run r = run({"--validate", "render", "--mode", "dvr", "--size", "16384x16384", "--out", out.string()}, "huge_frame");
  INFO("stderr: " << r.err);
  CHECK(exited_with(r.status, 1));
  const auto errors = lines_starting(r.err, "error: ");
  REQUIRE(errors.size() == 1);
  CHECK_THAT(errors[0], Catch::Contains("image size 16384x16384"));
  // (the limit it passes, by its Vulkan name, whichever this device has lowest)
  CHECK_THAT(errors[0], Catch::Contains("maxMemoryAllocationSize") || Catch::Contains("maxImageDimension2D") ||
                            Catch::Contains("is available on"));
  CHECK_THAT(r.err, !Catch::Contains("VK_") && !Catch::Contains(".cpp"));
  CHECK(fs::is_empty(out));
}

TEST_CASE("a mapped file truncated while it is read is one error line naming it, exit 1", "[faults][cli]") {
  const fs::path dir = test::scratch_dir("faults_truncated");
  // 4 MiB of voxels, mapped because of --map-above 1 (MB).
  const fs::path raw = dir / "big.raw";
  write_raw_ball(raw, 100);
  const fs::path logs = test::scratch_dir("faults_truncated_run");
  // The tool stops itself once the file is mapped and before anything reads it (a test-only hook):
  // the truncation then certainly comes between the mapping and the first read.
  const pid_t pid = start({"render", "--volume", raw.string(), "--map-above", "1", "--mode", "dvr",
                           "--size", "64x48", "--out", (dir / "out").string()},
                          logs, {"INTERFERO_TEST_STOP_AFTER_MAPPING=" + raw.string()});
  int status = 0;
  REQUIRE(waitpid(pid, &status, WUNTRACED) == pid);
  INFO("stderr: " << slurp(logs / "stderr"));
  REQUIRE(WIFSTOPPED(status));
  fs::resize_file(raw, 4096);  // one page left: every other page the mapping has is past the end
  kill(pid, SIGCONT);
  REQUIRE(waitpid(pid, &status, 0) == pid);
  const std::string err = slurp(logs / "stderr");
  INFO("stderr: " << err << "status: " << status);
  CHECK_FALSE(WIFSIGNALED(status));
  CHECK(exited_with(status, 1));
  const auto errors = lines_starting(err, "error: ");
  REQUIRE(errors.size() == 1);
  CHECK(errors[0] == "error: " + raw.string() + " changed while it was being read");
  CHECK_FALSE(fs::exists(dir / "out" / "dvr.png"));
}

TEST_CASE("a SIGBUS that is no mapped file's keeps its default action", "[faults][cli]") {
  const fs::path dir = test::scratch_dir("faults_other_sigbus");
  const fs::path raw = dir / "big.raw";
  write_raw_ball(raw, 100);
  const pid_t pid = start({"render", "--volume", raw.string(), "--map-above", "1", "--mode", "dvr", "--size", "64x48",
                           "--out", (dir / "out").string()},
                          dir, {"INTERFERO_TEST_STOP_AFTER_MAPPING=" + raw.string()});
  int status = 0;
  REQUIRE(waitpid(pid, &status, WUNTRACED) == pid);
  REQUIRE(WIFSTOPPED(status));
  // Sent by another process (si_code SI_USER): not a fault in a mapping, so not reported as one.
  kill(pid, SIGBUS);
  kill(pid, SIGCONT);
  REQUIRE(waitpid(pid, &status, 0) == pid);
  CHECK(WIFSIGNALED(status));
  CHECK(WTERMSIG(status) == SIGBUS);
  CHECK_THAT(slurp(dir / "stderr"), !Catch::Contains("changed while it was being read"));
}

TEST_CASE("a sidecar spacing outside 1e-9 to 1e9 is refused naming the file and the value", "[faults][cli][gpu]") {
  const fs::path dir = test::scratch_dir("faults_spacing_cli");
  // 1e38 um a voxel: the box's extent overflows float on the device, and the image came out empty
  // with exit 0.
  write_raw_ball(dir / "huge.raw", 16, "[1e38, 1e38, 1e38]");
  Run r = run({"--validate", "render", "--volume", (dir / "huge.raw").string(), "--mode", "dvr", "--size", "32x24", "--out",
               (dir / "out").string()},
              "spacing_huge");
  INFO("stderr: " << r.err);
  CHECK(exited_with(r.status, 1));
  const auto errors = lines_starting(r.err, "error: ");
  REQUIRE(errors.size() == 1);
  CHECK_THAT(errors[0], Catch::Contains((dir / "huge.raw").string() + ": spacing along x is 1e+38 um") &&
                            Catch::Contains("1e-09 to 1e+09 um"));
  CHECK_FALSE(fs::exists(dir / "out" / "dvr.png"));
  // The ends of the range render the ball: not an empty image.
  for (const char* sp : {"1e-9", "1e9"}) {
    const fs::path raw = dir / (std::string("end_") + sp + ".raw");
    write_raw_ball(raw, 16, fmt::format("[{0}, {0}, {0}]", sp));
    const fs::path out = dir / (std::string("out_") + sp);
    Run ok = run({"--validate", "render", "--volume", raw.string(), "--mode", "dvr", "--size", "32x24", "--out", out.string()},
                 std::string("spacing_end_") + sp);
    INFO("spacing " << sp << ", stderr: " << ok.err);
    REQUIRE(exited_with(ok.status, 0));
    auto exr = io::read_exr(out / "dvr.exr");
    REQUIRE(exr.ok());
    const std::vector<float>& red = exr->channels.at("R");
    CHECK(std::all_of(red.begin(), red.end(), [](float f) { return std::isfinite(f); }));
    CHECK(*std::max_element(red.begin(), red.end()) > *std::min_element(red.begin(), red.end()));  // the ball shows
  }
}

TEST_CASE("an MRC cell without a length on some axis is one warning line of `info`", "[faults][cli]") {
  const fs::path dir = test::scratch_dir("faults_mrc_info");
  std::vector<std::byte> b(1024 + 8 * 4);
  auto word = [&](int w, uint32_t v) { std::memcpy(b.data() + 4 * (w - 1), &v, 4); };
  for (int w : {1, 2, 3}) word(w, 2);
  for (int w : {8, 9, 10}) word(w, 2);
  word(4, 2);
  word(11, std::bit_cast<uint32_t>(3.0f)), word(12, std::bit_cast<uint32_t>(3.0f)), word(13, std::bit_cast<uint32_t>(-1.0f));
  std::memcpy(b.data() + 208, "MAP ", 4);
  const uint8_t machst[4] = {0x44, 0x44, 0, 0};
  std::memcpy(b.data() + 212, machst, 4);
  std::ofstream(dir / "m.mrc", std::ios::binary).write(reinterpret_cast<const char*>(b.data()), std::streamsize(b.size()));
  Run r = run({"info", (dir / "m.mrc").string()}, "mrc_info_run");
  INFO("stderr: " << r.err);
  CHECK(exited_with(r.status, 0));
  const auto warnings = lines_starting(r.err, "warning: ");
  REQUIRE(warnings.size() == 1);
  CHECK_THAT(warnings[0], Catch::Contains("m.mrc: CELLA 3 3 -1") && Catch::Contains("no length along z") &&
                              Catch::Contains("the x axis's 1.5 angstrom"));
}
