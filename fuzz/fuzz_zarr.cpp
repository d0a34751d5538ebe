// libFuzzer target: the Zarr / OME-Zarr reader on a store made from arbitrary bytes. The input is
// split at its first two NUL bytes into a `.zattrs`, a `.zarray` and one chunk; they are written into
// store folders of this process's own (the reader reads folders): the `.zarray` at the top of a bare
// store and as dataset "0" of an OME one, the chunk under the first chunk's name of a 2-, 3- and 5-D
// array with "." and of a 3-D array with "/" (separate stores: "0/0/0" and "0.0" cannot share one).
// The chunk is decoded by whichever compressor the `.zarray` names (zlib, gzip, zstd, blosc).
#include <interfero/io/zarr.hpp>

#include <nlohmann/json.hpp>

#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>

namespace fs = std::filesystem;

namespace {
void put(const fs::path& p, const std::string& s) {
  std::error_code ec;
  fs::create_directories(p.parent_path(), ec);
  std::ofstream(p, std::ios::binary).write(s.data(), std::streamsize(s.size()));
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string in(reinterpret_cast<const char*>(data), size);
  const size_t a = in.find('\0'), b = a == std::string::npos ? a : in.find('\0', a + 1);
  if (b == std::string::npos) return 0;
  const std::string attrs = in.substr(0, a), zarray = in.substr(a + 1, b - a - 1), chunk = in.substr(b + 1);
  // (a store whose few bytes promise a huge array of fill is valid and costs its size: the harness
  // keeps to arrays of at most 2^22 values, as -max_len keeps to small files)
  const auto meta = nlohmann::json::parse(zarray, nullptr, false);
  if (meta.is_object() && meta.contains("shape") && meta["shape"].is_array()) {
    double values = 1;
    for (const auto& n : meta["shape"]) values *= n.is_number() ? std::max(1.0, n.get<double>()) : 1.0;
    if (values > double(1 << 22)) return 0;
  }
  static const fs::path root = fs::temp_directory_path() / ("fuzz-zarr-" + std::to_string(::getpid()));
  std::error_code ec;
  fs::remove_all(root, ec);
  const char* stores[] = {"dot", "slash", "ome-dot", "ome-slash"};
  for (const char* store : stores) {
    const bool ome = store[0] == 'o', slash = std::string(store).find("slash") != std::string::npos;
    const fs::path array = ome ? root / store / "0" : root / store;
    if (ome) put(root / store / ".zattrs", attrs);
    put(array / ".zarray", zarray);
    if (slash) put(array / "0" / "0" / "0", chunk);
    else
      for (const char* k : {"0.0", "0.0.0", "0.0.0.0.0"}) put(array / k, chunk);
  }
  // Read into memory, and (a budget of 4 KiB) a row of chunks at a time through a decode cache.
  for (const char* store : stores)
    for (int level : {0, 1})
      for (uint64_t budget : {uint64_t(0), uint64_t(4096)}) {
        interfero::io::VolumeReadOptions options;
        options.level = level;
        options.time = options.channel = 0;
        options.map_above = budget;
        options.cache_dir = root / "cache";
        auto v = interfero::io::read_zarr(root / store, options);
        (void)v;
      }
  return 0;
}
