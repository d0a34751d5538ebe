// Fault injection, without a device: the one writer (core/atomic_file.hpp) against dead and live
// writers, and the decode cache (io/decode_cache.hpp) against header edits, copies that keep the
// mtime, files edited inside the cache and a hostile Zarr shape. Each test names the defect it
// guards (the issue "nothing lost, nothing stale, nothing crashes").
#include "test_support.hpp"

#include <interfero/core/atomic_file.hpp>
#include <interfero/io/decode_cache.hpp>
#include <interfero/io/pyramid_cache.hpp>
#include <interfero/io/volume_io.hpp>

#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstring>
#include <fstream>
#include <sstream>

namespace fs = std::filesystem;
using namespace interfero;

namespace {

void write_file(const fs::path& p, const void* data, size_t n) {
  std::ofstream(p, std::ios::binary | std::ios::trunc).write(static_cast<const char*>(data), std::streamsize(n));
}
void write_text(const fs::path& p, const std::string& s) { write_file(p, s.data(), s.size()); }

size_t temporaries_in(const fs::path& dir) {
  size_t n = 0;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec)) n += is_temporary_name(e.path().filename().string());
  return n;
}

// Options that send any file over 1 KiB through the decode cache in `dir`.
io::VolumeReadOptions through_cache(const fs::path& dir) {
  io::VolumeReadOptions o;
  o.map_above = 1024;
  o.cache_dir = dir;
  return o;
}

bool decoded_now(const io::VolumeFileInfo& fi) {
  for (const auto& n : fi.notes)
    if (n.find("decoded once into") != std::string::npos) return true;
  return false;
}

// int16 voxels 0, 1, 2, … (not a type the engine keeps: NRRD decodes them through the cache).
std::vector<int16_t> ramp16(size_t n) {
  std::vector<int16_t> v(n);
  for (size_t i = 0; i < n; ++i) v[i] = int16_t(i % 1000);
  return v;
}

}  // namespace

TEST_CASE("AtomicFile: each writer its own temporary; a commit replaces the target whole", "[faults]") {
  const fs::path dir = test::scratch_dir("faults_atomic");
  const fs::path target = dir / "out.txt";
  auto a = AtomicFile::create(target).take();
  auto b = AtomicFile::create(target).take();
  CHECK(a.temporary() != b.temporary());
  CHECK(is_temporary_name(a.temporary().filename().string()));
  CHECK(temporary_in_use(a.temporary()));
  REQUIRE(a.write(std::string_view("first")).ok());
  REQUIRE(b.write(std::string_view("second, longer")).ok());
  REQUIRE(a.commit().ok());
  REQUIRE(b.commit().ok());
  std::ifstream in(target);
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  CHECK(text == "second, longer");
  CHECK(temporaries_in(dir) == 0);
  {
    auto c = AtomicFile::create(target).take();
    REQUIRE(c.write(std::string_view("abandoned")).ok());
  }
  CHECK(temporaries_in(dir) == 0);
  // A rename that fails reports its own reason (the target is a folder that is not empty).
  fs::create_directories(dir / "full" / "x");
  auto d = AtomicFile::create(dir / "full").take();
  auto st = d.commit();
  REQUIRE_FALSE(st.ok());
  CHECK_THAT(st.error().message, Catch::Contains("renaming its temporary") && !Catch::Contains("Success"));
  CHECK(temporaries_in(dir) == 0);
}

TEST_CASE("AtomicFile: a dead writer's temporary is reclaimed at the next open, a live one's never", "[faults]") {
  const fs::path dir = test::scratch_dir("faults_orphans");
  const fs::path target = dir / "volume.voxels";
  int ready[2];
  REQUIRE(::pipe(ready) == 0);
  const pid_t child = ::fork();
  if (child == 0) {
    auto f = AtomicFile::create(target);
    if (!f) ::_exit(3);
    (void)f->write(std::string_view("half a decode"));
    (void)!::write(ready[1], "x", 1);
    ::pause();  // (killed here: its temporary stays, unlocked once it is dead)
    ::_exit(0);
  }
  char c;
  REQUIRE(::read(ready[0], &c, 1) == 1);
  REQUIRE(temporaries_in(dir) == 1);
  // Alive: another writer's open and a reclaim leave it alone.
  { auto other = AtomicFile::create(target).take(); }
  CHECK(reclaim_orphans(dir) == 0);
  CHECK(temporaries_in(dir) == 1);
  ::kill(child, SIGKILL);
  int status = 0;
  ::waitpid(child, &status, 0);
  CHECK(temporaries_in(dir) == 1);
  // Dead: the next open reclaims it.
  { auto next = AtomicFile::create(target).take(); }
  CHECK(temporaries_in(dir) == 0);
  ::close(ready[0]);
  ::close(ready[1]);
}

TEST_CASE("decode cache: an edit of a detached NRRD header is a new decode", "[faults]") {
  const fs::path dir = test::scratch_dir("faults_nhdr");
  const auto v = ramp16(16 * 16 * 16);
  write_file(dir / "data.raw", v.data(), v.size() * 2);
  auto header = [&](const char* endian) {
    write_text(dir / "v.nhdr", fmt::format("NRRD0004\ntype: short\ndimension: 3\nsizes: 16 16 16\nendian: {}\nencoding: raw\n"
                                           "data file: data.raw\n",
                                           endian));
  };
  header("little");
  io::VolumeFileInfo f1;
  auto a = io::open_volume(dir / "v.nhdr", &f1, nullptr, through_cache(dir / "cache")).take();
  CHECK(decoded_now(f1));
  CHECK(a.value(3) == 3);
  header("big");
  io::VolumeFileInfo f2;
  auto b = io::open_volume(dir / "v.nhdr", &f2, nullptr, through_cache(dir / "cache")).take();
  CHECK(decoded_now(f2));
  CHECK(b.value(3) == float(3 << 8));  // the other byte order, as the header now says
  // Unchanged since: mapped from the cache.
  io::VolumeFileInfo f3;
  auto c = io::open_volume(dir / "v.nhdr", &f3, nullptr, through_cache(dir / "cache")).take();
  CHECK_FALSE(decoded_now(f3));
  CHECK(c.value(3) == float(3 << 8));
}

TEST_CASE("decode cache: a NIfTI pair's scl_slope edit is a new decode", "[faults]") {
  const fs::path dir = test::scratch_dir("faults_nifti_pair");
  const auto v = ramp16(16 * 16 * 16);
  write_file(dir / "v.img", v.data(), v.size() * 2);
  auto header = [&](float slope) {
    std::vector<char> h(348, 0);
    auto put = [&](size_t off, const void* p, size_t n) { std::memcpy(h.data() + off, p, n); };
    const int32_t size = 348;
    put(0, &size, 4);
    const int16_t dim[8] = {3, 16, 16, 16, 1, 1, 1, 1};
    put(40, dim, sizeof dim);
    const int16_t datatype = 4, bitpix = 16;  // int16
    put(70, &datatype, 2);
    put(72, &bitpix, 2);
    const float pixdim[8] = {1, 1, 1, 1, 1, 1, 1, 1};
    put(76, pixdim, sizeof pixdim);
    const float intercept = 0;
    put(112, &slope, 4);
    put(116, &intercept, 4);
    put(344, "ni1\0", 4);
    write_file(dir / "v.hdr", h.data(), h.size());
  };
  header(1.0f);
  io::VolumeFileInfo f1;
  auto a = io::open_volume(dir / "v.hdr", &f1, nullptr, through_cache(dir / "cache")).take();
  CHECK(decoded_now(f1));
  CHECK(a.value(7) == 7);
  header(2.0f);
  io::VolumeFileInfo f2;
  auto b = io::open_volume(dir / "v.hdr", &f2, nullptr, through_cache(dir / "cache")).take();
  CHECK(decoded_now(f2));
  CHECK(b.value(7) == 14);
}

TEST_CASE("decode cache: a rewrite that keeps size and mtime (touch -r, cp -p) is seen", "[faults]") {
  const fs::path dir = test::scratch_dir("faults_same_mtime");
  auto write_volume = [&](int16_t add) {
    auto v = ramp16(16 * 16 * 16);
    for (auto& x : v) x = int16_t(x + add);
    write_file(dir / "data.raw", v.data(), v.size() * 2);
  };
  write_text(dir / "v.nhdr", "NRRD0004\ntype: short\ndimension: 3\nsizes: 16 16 16\nendian: little\nencoding: raw\ndata file: data.raw\n");
  write_volume(0);
  const auto mtime = fs::last_write_time(dir / "data.raw");
  auto a = io::open_volume(dir / "v.nhdr", nullptr, nullptr, through_cache(dir / "cache")).take();
  CHECK(a.value(5) == 5);
  // In place, the old mtime put back (touch -r): the same inode and size, a new ctime.
  write_volume(100);
  fs::last_write_time(dir / "data.raw", mtime);
  auto b = io::open_volume(dir / "v.nhdr", nullptr, nullptr, through_cache(dir / "cache")).take();
  CHECK(b.value(5) == 105);
  // A copy with its times kept (cp -p) over the old name: a new inode.
  write_volume(200);
  fs::copy_file(dir / "data.raw", dir / "copy.raw");
  fs::last_write_time(dir / "copy.raw", mtime);
  fs::rename(dir / "copy.raw", dir / "data.raw");
  auto c = io::open_volume(dir / "v.nhdr", nullptr, nullptr, through_cache(dir / "cache")).take();
  CHECK(c.value(5) == 205);
}

TEST_CASE("decode cache: a cache file edited after it was made is decoded again", "[faults]") {
  const fs::path dir = test::scratch_dir("faults_cache_edit");
  write_text(dir / "v.nhdr", "NRRD0004\ntype: short\ndimension: 3\nsizes: 64 64 64\nendian: little\nencoding: raw\ndata file: data.raw\n");
  const auto v = ramp16(64 * 64 * 64);
  write_file(dir / "data.raw", v.data(), v.size() * 2);
  io::VolumeFileInfo f1;
  auto a = io::open_volume(dir / "v.nhdr", &f1, nullptr, through_cache(dir / "cache")).take();
  REQUIRE(decoded_now(f1));
  fs::path voxels;
  for (const auto& e : fs::directory_iterator(dir / "cache"))
    if (e.path().extension() == ".voxels") voxels = e.path();
  REQUIRE(!voxels.empty());
  a = {};
  SECTION("valid floats written over it") {
    std::vector<float> other(64 * 64 * 64, 0.5f);
    write_file(voxels, other.data(), other.size() * 4);
    CHECK(fs::file_size(voxels) == other.size() * 4);  // (the same size: only the sum tells)
  }
  SECTION("one NaN in its middle") {
    std::fstream f(voxels, std::ios::binary | std::ios::in | std::ios::out);
    const float nan = std::nanf("");
    f.seekp(std::streamoff(4 * (64 * 64 * 64 / 2)));
    f.write(reinterpret_cast<const char*>(&nan), 4);
    CHECK(f.good());
  }
  CHECK_FALSE(io::verify_cache_file(voxels, true).ok());
  io::VolumeFileInfo f2;
  auto b = io::open_volume(dir / "v.nhdr", &f2, nullptr, through_cache(dir / "cache")).take();
  CHECK(decoded_now(f2));
  CHECK(io::verify_cache_file(voxels, true).ok());
  for (uint64_t i : {uint64_t(5), uint64_t(64 * 64 * 64 / 2), uint64_t(64 * 64 * 64 - 1)}) CHECK(b.value(i) == float(v[i]));
}

TEST_CASE("decode cache: statistics edited in the cache are computed again", "[faults]") {
  const fs::path dir = test::scratch_dir("faults_stats_edit");
  write_text(dir / "v.nhdr", "NRRD0004\ntype: short\ndimension: 3\nsizes: 64 64 64\nendian: little\nencoding: raw\ndata file: data.raw\n");
  const auto v = ramp16(64 * 64 * 64);
  write_file(dir / "data.raw", v.data(), v.size() * 2);
  auto vol = io::open_volume(dir / "v.nhdr", nullptr, nullptr, through_cache(dir / "cache")).take();
  REQUIRE(vol.mapped);
  const auto st = io::full_resolution_stats(dir / "v.nhdr", vol, dir / "cache", nullptr).take();
  CHECK(st.max == 999);
  fs::path stats;
  for (const auto& e : fs::directory_iterator(dir / "cache"))
    if (e.path().string().find(".stats.json") != std::string::npos) stats = e.path();
  REQUIRE(!stats.empty());
  // The maximum tripled, as a hand edit (or a bad disk) would leave it.
  std::ifstream in(stats);
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  in.close();
  const size_t at = text.find("999");
  REQUIRE(at != std::string::npos);
  text.replace(at, 3, "2997");
  write_text(stats, text);
  std::vector<std::string> notes;
  const auto again = io::full_resolution_stats(dir / "v.nhdr", vol, dir / "cache", &notes).take();
  CHECK(again.max == 999);
  REQUIRE(!notes.empty());
  CHECK_THAT(notes.back(), Catch::Contains("computed and kept"));
}

TEST_CASE("decode cache: a hostile .zarray shape is refused at once, nothing written", "[faults]") {
  const fs::path dir = test::scratch_dir("faults_zarr_hostile");
  const fs::path store = dir / "huge.zarr";
  fs::create_directories(store);
  write_text(store / ".zarray", R"({"zarr_format": 2, "shape": [100000, 100000, 100000], "chunks": [100, 100, 100],
    "dtype": "<f4", "compressor": null, "fill_value": 0, "order": "C", "filters": null})");
  const auto t0 = std::chrono::steady_clock::now();
  auto v = io::open_volume(store, nullptr, nullptr, through_cache(dir / "cache"));
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  REQUIRE_FALSE(v.ok());
  CHECK_THAT(v.error().message, Catch::Contains("4000000.0 GB of voxels") && Catch::Contains("GB free"));
  // (not a speed test: the old code stat'ed a billion possible chunk names, over 60 s here, where the
  // bound refuses before any listing, in milliseconds)
  CHECK(s < 1.0);
  std::error_code ec;
  CHECK((!fs::exists(dir / "cache", ec) || fs::is_empty(dir / "cache", ec)));
}
