// `interfero cache [--clear | --verify]`: the decode cache (io/decode_cache.hpp), where large files
// that cannot be used as they lie are decoded once and pyramid levels are kept. It is never trimmed
// by itself: this lists what it holds (each file, its size), clears it (never a temporary a running
// writer holds: core/atomic_file.hpp) and checks every byte of it against its checksums.
#include "commands.hpp"

#include <interfero/core/atomic_file.hpp>
#include <interfero/io/decode_cache.hpp>

#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <vector>

namespace interfero::tool {

namespace fs = std::filesystem;

namespace {
bool ends_with(const std::string& n, const std::string& tail) {
  return n.size() > tail.size() && n.compare(n.size() - tail.size(), tail.size(), tail) == 0;
}
// Interfero's own files there: decoded voxels and their checksums, levels, statistics, and
// temporaries (a running writer's, or one a stopped run left).
bool ours(const fs::path& p) {
  const std::string n = p.filename().string();
  return ends_with(n, ".voxels") || ends_with(n, ".voxels.sum") || ends_with(n, ".stats.json") || is_temporary_name(n);
}
}  // namespace

Status cmd_cache(bool clear, bool verify) {
  const fs::path dir = io::default_cache_dir();
  std::error_code ec;
  std::vector<fs::directory_entry> files;
  if (fs::is_directory(dir, ec))
    for (const auto& e : fs::directory_iterator(dir, ec))
      if (e.is_regular_file(ec) && ours(e.path())) files.push_back(e);
  if (ec) return input_error(fmt::format("{}: the decode cache cannot be listed ({})", dir.string(), ec.message()));
  std::sort(files.begin(), files.end(), [](const auto& a, const auto& b) { return a.path() < b.path(); });
  uint64_t total = 0;
  for (const auto& f : files) total += f.file_size(ec);
  if (verify) {
    // (every byte read and hashed: about the disk's read speed; XXH3 itself runs at several GB/s)
    size_t bad = 0, checked = 0;
    uint64_t bytes = 0;
    const auto t0 = std::chrono::steady_clock::now();
    for (const auto& f : files) {
      if (!ends_with(f.path().filename().string(), ".voxels")) continue;
      ++checked;
      bytes += f.file_size(ec);
      if (Status s = io::verify_cache_file(f.path(), true); !s) {
        ++bad;
        spdlog::warn("{} (it is decoded again at its next use)", s.error().message);
        fs::remove(f.path(), ec);
      }
    }
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::printf("decode cache %s: %zu decoded files checked (%.1f MB in %.2f s), %zu did not match their checksums%s\n",
                dir.string().c_str(), checked, double(bytes) / 1e6, s, bad, bad ? " (removed)" : "");
    return Ok{};
  }
  if (!clear) {
    std::printf("decode cache %s: %zu files, %.1f MB\n", dir.string().c_str(), files.size(), double(total) / 1e6);
    for (const auto& f : files) std::printf("  %10.1f MB  %s\n", double(f.file_size(ec)) / 1e6, f.path().filename().string().c_str());
    return Ok{};
  }
  uint64_t freed = 0;
  size_t removed = 0, live = 0;
  for (const auto& f : files) {
    const uint64_t size = f.file_size(ec);
    if (is_temporary_name(f.path().filename().string()) && temporary_in_use(f.path())) {
      ++live;  // (a running render's: removing it would fail that render)
      continue;
    }
    if (fs::remove(f.path(), ec)) {
      freed += size;
      ++removed;
    } else if (ec) {
      return input_error(fmt::format("{}: cannot be removed ({})", f.path().string(), ec.message()));
    }
  }
  std::printf("decode cache %s: removed %zu files, %.1f MB%s\n", dir.string().c_str(), removed, double(freed) / 1e6,
              live ? fmt::format(" ({} being written by a running process kept)", live).c_str() : "");
  return Ok{};
}

}  // namespace interfero::tool
