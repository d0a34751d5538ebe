#include "bench_readers.hpp"

#include <interfero/core/atomic_file.hpp>
#include <interfero/core/byte_buffer.hpp>
#include <interfero/io/nrrd.hpp>
#include <interfero/io/volume_io.hpp>
#include <interfero/app/phantom.hpp>

#include <nlohmann/json.hpp>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>

namespace interfero::tool {

namespace fs = std::filesystem;

namespace {

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0 : v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
}

// (through the one writer: a full disk leaves the old file, or none, never a truncated specimen)
Status write_bytes(const fs::path& p, const std::vector<std::byte>& header, const scene::Volume& v) {
  IFO_TRY(f, AtomicFile::create(p));
  IFO_TRY_STATUS(f.write(header));
  IFO_TRY_STATUS(f.write(v.voxels()));
  return f.commit();
}

// MRC2014, mode 2, 1 angstrom voxels.
std::vector<std::byte> mrc_header(const scene::Volume& v) {
  std::vector<std::byte> h(1024);
  auto word = [&](int w, uint32_t x) { std::memcpy(h.data() + 4 * (w - 1), &x, 4); };
  auto wordf = [&](int w, float x) { std::memcpy(h.data() + 4 * (w - 1), &x, 4); };
  for (int a = 0; a < 3; ++a) {
    word(1 + a, uint32_t(v.dims[a]));
    word(8 + a, uint32_t(v.dims[a]));
    wordf(11 + a, float(v.dims[a]));
    word(17 + a, uint32_t(a + 1));
  }
  word(4, 2);
  std::memcpy(h.data() + 208, "MAP ", 4);
  const uint8_t machst[4] = {0x44, 0x44, 0, 0};
  std::memcpy(h.data() + 212, machst, 4);
  return h;
}

// NIfTI-1 single file, float32, 1 mm voxels.
std::vector<std::byte> nifti_header(const scene::Volume& v) {
  std::vector<std::byte> h(352);
  auto put = [&](size_t off, const void* p, size_t n) { std::memcpy(h.data() + off, p, n); };
  const int32_t size = 348;
  put(0, &size, 4);
  const int16_t dim[8] = {3, int16_t(v.dims[0]), int16_t(v.dims[1]), int16_t(v.dims[2]), 1, 1, 1, 1};
  put(40, dim, sizeof dim);
  const int16_t datatype = 16, bitpix = 32;
  put(70, &datatype, 2);
  put(72, &bitpix, 2);
  const float pixdim[8] = {1, 1, 1, 1, 1, 1, 1, 1};
  put(76, pixdim, sizeof pixdim);
  const float vox_offset = 352, slope = 1;
  put(108, &vox_offset, 4);
  put(112, &slope, 4);
  const char units = 2;
  put(123, &units, 1);
  put(344, "n+1\0", 4);
  return h;
}

// Reads the file's bytes, as a plain sequential reader would (4 MiB at a time), into `buf`, or
// (fresh) into a newly allocated buffer of the size a volume takes: the least any reader pays to
// hold the data in memory (first touch of its pages included).
double time_read(const fs::path& p, std::vector<char>& reused, bool fresh) {
  const auto t0 = std::chrono::steady_clock::now();
  ByteBuffer mine;
  char* dst = reused.data();
  size_t cap = reused.size();
  if (fresh) {
    mine.resize(fs::file_size(p));
    dst = reinterpret_cast<char*>(mine.data());
    cap = mine.size();
  }
  std::FILE* f = std::fopen(p.c_str(), "rb");
  if (!f) return 0;
  size_t got = 0, n = 0;
  while (got < cap && (n = std::fread(dst + got, 1, std::min<size_t>(4u << 20, cap - got), f)) > 0) got += n;
  std::fclose(f);
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

Status cmd_bench_readers(const std::string& dir_name, int runs, bool json) {
  const fs::path dir(dir_name);
  std::error_code ec;
  fs::create_directories(dir, ec);
  spdlog::info("writing a 512x512x192 float32 specimen (microvilli) in four formats to {}", dir.string());
  IFO_TRY(v, app::make_phantom("microvilli", {512, 512, 192}));
  struct Format {
    std::string name;
    fs::path file;
  };
  std::vector<Format> formats = {{"NRRD", dir / "specimen.nrrd"},
                                 {"MRC", dir / "specimen.mrc"},
                                 {"NIfTI", dir / "specimen.nii"},
                                 {"raw+sidecar", dir / "specimen.raw"}};
  IFO_TRY_STATUS(io::write_nrrd(formats[0].file, v, false));
  IFO_TRY_STATUS(write_bytes(formats[1].file, mrc_header(v), v));
  IFO_TRY_STATUS(write_bytes(formats[2].file, nifti_header(v), v));
  IFO_TRY_STATUS(write_bytes(formats[3].file, {}, v));
  IFO_TRY_STATUS(write_file_atomically(dir / "specimen.raw.json",
                                       R"({"dims": [512, 512, 192], "type": "float32", "spacing": [1, 1, 1], "unit": "nm"})"));

  std::vector<char> buf(v.data.size() + (1u << 20));
  nlohmann::json rows = nlohmann::json::array();
  if (!json)
    std::printf("%-12s %9s %9s %9s %8s %8s   (medians of %d interleaved runs, warm page cache)\n", "format", "read ms",
                "read+new", "open ms", "/read", "/read+new", runs);
  for (const auto& f : formats) {
    time_read(f.file, buf, false);  // warm the page cache
    std::vector<double> read_ms, fresh_ms, open_ms;
    for (int r = 0; r < runs; ++r) {
      read_ms.push_back(time_read(f.file, buf, false));
      fresh_ms.push_back(time_read(f.file, buf, true));
      const auto t0 = std::chrono::steady_clock::now();
      IFO_TRY(vol, io::open_volume(f.file));
      IFO_TRY(stats, scene::sanitize_volume(vol, scene::NonFinitePolicy::Error, f.file.string()));
      (void)stats;
      open_ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
    }
    const double rm = median(read_ms), fm = median(fresh_ms), om = median(open_ms);
    if (json)
      rows.push_back({{"format", f.name}, {"read_ms", rm}, {"read_new_buffer_ms", fm}, {"open_ms", om},
                      {"ratio_to_read", om / rm}, {"ratio_to_read_new_buffer", om / fm}});
    else
      std::printf("%-12s %9.1f %9.1f %9.1f %8.2f %8.2f\n", f.name.c_str(), rm, fm, om, om / rm, om / fm);
  }
  if (json) std::printf("%s\n", nlohmann::json{{"readers", rows}, {"runs", runs}}.dump(2).c_str());
  return Ok{};
}

}  // namespace interfero::tool
