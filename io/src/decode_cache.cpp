#include <interfero/io/decode_cache.hpp>

#include <interfero/core/mapped_file.hpp>

#include <fmt/format.h>

#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>

namespace fs = std::filesystem;

namespace interfero::io {

fs::path default_cache_dir() {
  if (const char* x = std::getenv("XDG_CACHE_HOME"); x && *x) return fs::path(x) / "interfero";
  if (const char* h = std::getenv("HOME"); h && *h) return fs::path(h) / ".cache" / "interfero";
  return fs::path("/tmp/interfero-cache");
}

uint64_t cache_hash(std::string_view s, uint64_t h) {
  for (unsigned char c : s) h = (h ^ c) * 1099511628211ull;
  return h;
}

fs::path cache_path(const fs::path& source, const scene::Volume& v, const fs::path& cache_dir, const std::string& tag,
                    const std::string& suffix) {
  std::error_code ec;
  const fs::path abs = fs::absolute(source, ec);
  const auto size = fs::file_size(source, ec);
  const auto mtime = fs::last_write_time(source, ec).time_since_epoch().count();
  const uint64_t key = cache_hash(fmt::format("{}|{}|{}|{}x{}x{}|{}|{}", abs.string(), size, mtime, v.dims[0], v.dims[1],
                                         v.dims[2], scene::voxel_type_name(v.type), tag));
  return cache_dir / fmt::format("{}-{:016x}{}{}{}", source.filename().string(), key, tag.empty() ? "" : ".", tag, suffix);
}

Result<scene::Volume> decode_through_cache(const fs::path& source, scene::Volume v, const SliceDecoder& decode,
                                           const fs::path& cache_dir, std::vector<std::string>* notes,
                                           const std::string& tag) {
  std::error_code ec;
  const uint64_t slice = uint64_t(v.dims[0]) * uint64_t(v.dims[1]) * scene::voxel_type_size(v.type);
  const uint64_t bytes = slice * uint64_t(v.dims[2]);
  const fs::path cached = cache_path(source, v, cache_dir, tag, ".voxels");
  if (!(fs::exists(cached, ec) && fs::file_size(cached, ec) == bytes)) {
    fs::create_directories(cache_dir, ec);
    // (each process its own part: two opening the same file at once both decode, and the last
    // rename leaves a whole file either way)
    const fs::path part = fmt::format("{}.part{}", cached.string(), ::getpid());
    const auto t0 = std::chrono::steady_clock::now();
    {
      std::ofstream f(part, std::ios::binary | std::ios::trunc);
      if (!f) return input_error(fmt::format("{}: its decode cache {} cannot be written", source.string(), part.string()));
      std::vector<std::byte> buf(slice);
      for (int64_t z = 0; z < v.dims[2] && f; ++z) {
        if (Status s = decode(z, buf.data()); !s) {
          f.close();
          fs::remove(part, ec);
          return s.error();
        }
        f.write(reinterpret_cast<const char*>(buf.data()), std::streamsize(slice));
      }
      f.flush();
      if (!f) {
        f.close();
        fs::remove(part, ec);
        return input_error(fmt::format("{}: writing its decode cache {} failed (is the disk full?)", source.string(),
                                       part.string()));
      }
    }
    fs::rename(part, cached, ec);
    if (ec) return input_error(fmt::format("{}: its decode cache {} cannot be renamed: {}", source.string(), cached.string(), ec.message()));
    if (notes)
      notes->push_back(fmt::format("decoded once into {} ({:.0f} MiB, {:.1f} s); mapped from there", cached.string(),
                                   double(bytes) / (1 << 20),
                                   std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count()));
  } else if (notes) {
    notes->push_back(fmt::format("mapped from its decode cache {}", cached.string()));
  }
  IFO_TRY(mapping, MappedFile::open(cached));
  v.data = {};
  v.mapped = std::move(mapping);
  v.mapped_offset = 0;
  return v;
}

}  // namespace interfero::io
