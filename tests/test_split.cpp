// A render split over processes (`mpirun -np N interfero render ...`, render/split_reduce.hpp): every
// output equals the single process's, and a process that fails stops them all with its message.
#include "test_support.hpp"

#include <interfero/io/image_io.hpp>
#include <interfero/app/phantom.hpp>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <map>
#include <sstream>
#include <sys/wait.h>

namespace fs = std::filesystem;
using namespace interfero;

namespace {

struct Run {
  int code = -1;
  std::string err;
};

// Open MPI refuses to run as root without these (`./interfero test` runs as root in CI's fresh root).
void allow_root() {
  setenv("OMPI_ALLOW_RUN_AS_ROOT", "1", 1);
  setenv("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1", 1);
  // (one machine: no network interfaces to probe, no warning about them)
  setenv("OMPI_MCA_btl", "self,vader", 1);
}

Run run(const std::string& cmd, const fs::path& dir, const std::string& name) {
  const fs::path err = dir / (name + ".stderr");
  const int status = std::system((cmd + " >" + (dir / (name + ".stdout")).string() + " 2>" + err.string()).c_str());
  std::ifstream f(err);
  std::stringstream ss;
  ss << f.rdbuf();
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, ss.str()};
}

std::string mpirun(int n) { return std::string(INTERFERO_MPIEXEC) + " --oversubscribe -np " + std::to_string(n) + " "; }

// The cell phantom as a raw file with its sidecar (mapped: each process reads its own slab).
fs::path write_raw_cell(const fs::path& dir, int64_t n) {
  auto v = app::make_phantom("cell", n).take();
  const fs::path raw = dir / "cell.raw";
  std::ofstream(raw, std::ios::binary).write(reinterpret_cast<const char*>(v.data.data()), std::streamsize(v.data.size()));
  std::ofstream(dir / "cell.raw.json") << "{\"dims\": [" << n << ", " << n << ", " << n
                                       << "], \"type\": \"uint16\", \"spacing\": [1, 1, 1]}";
  return raw;
}

struct Diff {
  double max_abs = 0;    // the largest difference
  double max_value = 0;  // the largest |value| in the reference
};

// The largest difference per "file:channel" over every EXR in `a` (the same files must be in `b`).
std::map<std::string, Diff> compare_outputs(const fs::path& a, const fs::path& b) {
  std::map<std::string, Diff> d;
  size_t files = 0;
  for (const auto& e : fs::directory_iterator(a)) {
    if (e.path().extension() != ".exr") continue;
    ++files;
    auto x = io::read_exr(e.path());
    auto y = io::read_exr(b / e.path().filename());
    INFO(e.path().filename().string());
    REQUIRE(x.ok());
    REQUIRE(y.ok());
    REQUIRE(x->channels.size() == y->channels.size());
    for (const auto& [name, values] : x->channels) {
      REQUIRE(y->channels.count(name) == 1);
      const auto& other = y->channels.at(name);
      REQUIRE(other.size() == values.size());
      // A compensated channel is its two words' sum (NAME + NAME_lo, in double).
      if (name.size() > 3 && name.substr(name.size() - 3) == "_lo") continue;
      const std::vector<float>* lo_x = x->channels.count(name + "_lo") ? &x->channels.at(name + "_lo") : nullptr;
      const std::vector<float>* lo_y = y->channels.count(name + "_lo") ? &y->channels.at(name + "_lo") : nullptr;
      Diff& m = d[e.path().stem().string() + ":" + name];
      for (size_t i = 0; i < values.size(); ++i) {
        const double vx = double(values[i]) + (lo_x ? double((*lo_x)[i]) : 0.0);
        const double vy = double(other[i]) + (lo_y ? double((*lo_y)[i]) : 0.0);
        const double diff = std::abs(vx - vy);
        if (!(diff <= m.max_abs)) m.max_abs = diff;  // (a NaN counts)
        m.max_value = std::max(m.max_value, std::abs(vx));
      }
    }
  }
  CHECK(files >= 4);  // dvr, pcvr, dicvr, the composite
  return d;
}

}  // namespace

TEST_CASE("a render split over 1 to 4 processes equals one process's, lenses and slicer on", "[mpi][gpu]") {
  allow_root();
  const fs::path dir = test::scratch_dir("split");
  const fs::path raw = write_raw_cell(dir, 72);  // 9 cells of 8 slices: 4 processes get 2, 2, 2 and 3
  // Termination off (alpha 1): "over" then agrees to rounding whatever slab a ray stops in.
  const std::string common = " render --validate --volume " + raw.string() +
                             " --mode dvr --mode pcvr --mode dicvr --size 160x120 --lens dicvr:circle:80,60,28"
                             " --lens pcvr:rect:8,8,50,40 --termination-alpha 1 ";
  // The slicer's slab, 6 voxels about z = 36: inside one process's slab for 2, 3 and 4 processes.
  const std::string sliced = " --slab 0,6";
  // An eye level with the volume's middle (elevation 0): its rays go up through some slabs and down
  // through others, so "over" combines in both orders in one frame.
  const fs::path level = dir / "level.json";
  std::ofstream(level) << R"({"interfero_scene": 1, "volume": {"file": ")" << raw.string()
                       << R"("}, "camera": {"projection": "perspective", "azimuth_deg": 30, "elevation_deg": 0, "fov_deg": 40}})";
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"whole", ""}, {"slab", sliced}, {"level", " " + level.string()}};
  for (const auto& [tag, extra] : cases) {
    REQUIRE(run(std::string(INTERFERO_BIN) + common + extra + " --out " + (dir / (tag + "1")).string(), dir, tag + "1").code == 0);
    for (int n = 1; n <= 4; ++n) {
      const fs::path out = dir / (tag + "np" + std::to_string(n));
      Run r = run(mpirun(n) + INTERFERO_BIN + common + extra + " --out " + out.string(), dir, tag + "np" + std::to_string(n));
      INFO(tag << ", " << n << " processes: " << r.err);
      REQUIRE(r.code == 0);
      // Split for real: rank 0 cast its own slab's bricks, of a file it mapped (one process under
      // mpirun is a plain render).
      if (n > 1) CHECK_THAT(r.err, Catch::Contains("is mapped, not read") && Catch::Contains("this process's slab bricks"));
      for (const auto& [channel, diff] : compare_outputs(dir / (tag + "1"), out)) {
        INFO(channel << ": largest difference " << diff.max_abs << " (largest value " << diff.max_value << ")");
        // Float rounding, as between one image and bricks (test_bricks.cpp): the slabs' bricks form
        // their texture coordinates apart (filter weights move by ~1 ulp), and each slab's partial
        // is composited or summed from zero, then combined in double. Measured (lavapipe, 1 to 4
        // processes, three views): colour 3.7e-6; OPD 5.2e-7 and dOPD 3.0e-6 of their largest values.
        const bool opd = channel.find(":opd") != std::string::npos, dopd = channel.find(":dopd") != std::string::npos;
        CHECK(diff.max_abs <= (opd ? 5e-6 * diff.max_value : dopd ? 5e-5 * diff.max_value : 2e-5));
        if (opd || dopd) CHECK(diff.max_value > 0);
      }
    }
  }
}

TEST_CASE("a process that cannot read its slab stops every process with its message", "[mpi][gpu]") {
  allow_root();
  const fs::path dir = test::scratch_dir("split_fail");
  const fs::path raw = write_raw_cell(dir, 24);
  const fs::path out = dir / "out";
  // Three processes (MPMD): the third is given a file that does not exist.
  const std::string args = " render --size 32x24 --out " + out.string() + " --volume ";
  const std::string cmd = std::string(INTERFERO_MPIEXEC) + " --oversubscribe -np 2 " + INTERFERO_BIN + args + raw.string() +
                          " : -np 1 " + INTERFERO_BIN + args + (dir / "missing.raw").string();
  Run r = run(cmd, dir, "fail");
  INFO(r.err);
  CHECK(r.code == 1);
  // One line of ours (mpirun adds its own report of the exit code after it).
  size_t lines = 0;
  for (size_t p = r.err.find("error: "); p != std::string::npos; p = r.err.find("error: ", p + 1)) ++lines;
  CHECK(lines == 1);
  CHECK_THAT(r.err, Catch::Contains("error: rank 2: ") && Catch::Contains("missing.raw: no such file"));
  CHECK_FALSE(fs::exists(out));
}

// (Process 0 decodes it before the others open it, ui/session/session.cpp; what is checked here is
// the outcome — the same images, one whole cache file and no part left — not the order itself.)
TEST_CASE("a split render of a file decoded into the cache equals one process's and leaves one whole cache file",
          "[mpi][gpu]") {
  allow_root();
  const fs::path dir = test::scratch_dir("split_cache");
  // The cell as big-endian uint16 NRRD: not usable as it lies, so decoded into the cache.
  auto v = app::make_phantom("cell", 48).take();
  {
    std::ofstream f(dir / "cell_be.nrrd", std::ios::binary);
    f << "NRRD0004\ntype: ushort\ndimension: 3\nsizes: 48 48 48\nendian: big\nencoding: raw\n\n";
    for (uint64_t i = 0; i < v.voxel_count(); ++i) {
      uint16_t x;
      std::memcpy(&x, v.data.data() + 2 * i, 2);
      x = uint16_t((x >> 8) | (x << 8));
      f.write(reinterpret_cast<const char*>(&x), 2);
    }
  }
  const fs::path cache = dir / "cache";
  fs::remove_all(cache);
  setenv("XDG_CACHE_HOME", cache.string().c_str(), 1);
  const std::string common = " render --validate --volume " + (dir / "cell_be.nrrd").string() +
                             " --mode dvr --mode pcvr --mode dicvr --size 96x72 --lens pcvr:circle:48,36,16"
                             " --termination-alpha 1 ";
  Run r = run(mpirun(3) + INTERFERO_BIN + common + " --out " + (dir / "np3").string(), dir, "np3");
  INFO(r.err);
  REQUIRE(r.code == 0);
  CHECK_THAT(r.err, Catch::Contains("decoded once into"));
  REQUIRE(run(std::string(INTERFERO_BIN) + common + " --out " + (dir / "one").string(), dir, "one").code == 0);
  unsetenv("XDG_CACHE_HOME");
  std::vector<std::string> files;
  for (const auto& e : fs::directory_iterator(cache / "interfero")) files.push_back(e.path().filename().string());
  std::sort(files.begin(), files.end());
  INFO("cache: " << files.size() << " files");
  // (one decoded file and its checksums)
  REQUIRE(files.size() == 2);
  CHECK(files[0].substr(files[0].size() - 7) == ".voxels");
  CHECK(files[1] == files[0] + ".sum");
  for (const auto& [channel, diff] : compare_outputs(dir / "one", dir / "np3")) {
    INFO(channel << ": largest difference " << diff.max_abs << " (largest value " << diff.max_value << ")");
    const bool opd = channel.find(":opd") != std::string::npos, dopd = channel.find(":dopd") != std::string::npos;
    CHECK(diff.max_abs <= (opd ? 5e-6 * diff.max_value : dopd ? 5e-5 * diff.max_value : 2e-5));
  }
}
