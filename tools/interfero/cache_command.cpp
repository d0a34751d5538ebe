// `interfero cache [--clear]`: the decode cache (io/decode_cache.hpp), where large files that cannot
// be used as they lie are decoded once and pyramid levels are kept. It is never trimmed by itself:
// this lists what it holds (each file, its size, when it was last written) and clears it.
#include "commands.hpp"

#include <interfero/io/decode_cache.hpp>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <vector>

namespace interfero::tool {

namespace fs = std::filesystem;

namespace {
// Interfero's own files there: decoded voxels, levels, statistics, and part files a stopped run left.
bool ours(const fs::path& p) {
  const std::string n = p.filename().string();
  return p.extension() == ".voxels" || (n.size() > 11 && n.substr(n.size() - 11) == ".stats.json") ||
         n.find(".voxels.part") != std::string::npos || n.find(".stats.json.part") != std::string::npos;
}
}  // namespace

Status cmd_cache(bool clear) {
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
  if (!clear) {
    std::printf("decode cache %s: %zu files, %.1f MB\n", dir.string().c_str(), files.size(), double(total) / 1e6);
    for (const auto& f : files) std::printf("  %10.1f MB  %s\n", double(f.file_size(ec)) / 1e6, f.path().filename().string().c_str());
    return Ok{};
  }
  uint64_t freed = 0;
  size_t removed = 0;
  for (const auto& f : files) {
    const uint64_t size = f.file_size(ec);
    if (fs::remove(f.path(), ec)) {
      freed += size;
      ++removed;
    } else if (ec) {
      return input_error(fmt::format("{}: cannot be removed ({})", f.path().string(), ec.message()));
    }
  }
  std::printf("decode cache %s: removed %zu files, %.1f MB\n", dir.string().c_str(), removed, double(freed) / 1e6);
  return Ok{};
}

}  // namespace interfero::tool
