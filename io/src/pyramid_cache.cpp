#include <interfero/io/pyramid_cache.hpp>

#include <interfero/io/decode_cache.hpp>
#include <interfero/scene/pyramid.hpp>

#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <spdlog/spdlog.h>

#include <memory>

namespace interfero::io {

namespace {
// What a level or the statistics are made from: the file opened, and the file level 0 is mapped
// from (its data file, or its own decode cache, whose name already holds every input of its decode).
CacheKey derived_key(const std::filesystem::path& source, const scene::Volume& full) {
  CacheKey key{{source}, {}};
  if (full.mapped && !full.mapped->path().empty() && full.mapped->path() != source) key.files.push_back(full.mapped->path());
  return key;
}
}  // namespace

Result<scene::Volume> volume_level(const std::filesystem::path& source, const scene::Volume& full, int level,
                                   const std::filesystem::path& cache_dir, std::vector<std::string>* notes) {
  const int levels = scene::level_count(full.dims, 1);
  if (level < 0 || level >= levels)
    return input_error(fmt::format("level {} of {}: it has levels 0 to {} ({}x{}x{} voxels down to {}x{}x{})", level,
                                   source.empty() ? std::string("the volume") : source.string(), levels - 1, full.dims[0],
                                   full.dims[1], full.dims[2], scene::level_dims(full.dims, levels - 1)[0],
                                   scene::level_dims(full.dims, levels - 1)[1], scene::level_dims(full.dims, levels - 1)[2]));
  // (level 0 of a volume in memory: the caller's own, copied)
  auto current = std::make_shared<scene::Volume>();
  const scene::Volume* fine = &full;
  for (int k = 1; k <= level; ++k) {
    if (fine->mapped && !source.empty()) {
      const scene::Volume* from = fine;
      const SliceDecoder decode = [from](int64_t z, std::byte* out) -> Status {
        scene::downsample_slice(*from, z, out);
        return Ok{};
      };
      IFO_TRY(next, decode_through_cache(derived_key(source, full), scene::coarser_geometry(*fine), decode, cache_dir, notes, fmt::format("L{}", k)));
      current = std::make_shared<scene::Volume>(std::move(next));
    } else {
      current = std::make_shared<scene::Volume>(scene::downsample(*fine));
    }
    fine = current.get();
  }
  if (level == 0) return scene::Volume(full);
  return std::move(*current);
}

Result<scene::VolumeStats> full_resolution_stats(const std::filesystem::path& source, const scene::Volume& full,
                                                 const std::filesystem::path& cache_dir, std::vector<std::string>* notes) {
  if (!full.mapped || source.empty()) return scene::compute_stats(full);
  namespace fs = std::filesystem;
  const fs::path file = cache_path(derived_key(source, full), full, cache_dir, "stats", ".json");
  std::error_code ec;
  if (fs::exists(file, ec)) {
    // (a damaged or edited file is computed again and replaced)
    auto text = read_checked_json(file);
    const auto j = text ? nlohmann::json::parse(*text, nullptr, false) : nlohmann::json();
    if (j.is_object() && j.contains("min") && j.contains("max") && j.contains("mean") && j.contains("std") &&
        j.contains("nonfinite")) {
      scene::VolumeStats st;
      st.min = j["min"].get<double>();
      st.max = j["max"].get<double>();
      st.mean = j["mean"].get<double>();
      st.std = j["std"].get<double>();
      st.nonfinite = j["nonfinite"].get<uint64_t>();
      if (notes) notes->push_back(fmt::format("the full resolution's statistics from {}", file.string()));
      return st;
    }
    spdlog::warn("{}: its statistics in the decode cache do not match their checksum ({}): computed again", source.string(),
                 text ? std::string("not the statistics") : text.error().message);
  }
  const scene::VolumeStats st = scene::compute_stats(full);
  fs::create_directories(cache_dir, ec);
  // (nlohmann writes the shortest digits that read back as the same double)
  const std::string json =
      nlohmann::json{{"min", st.min}, {"max", st.max}, {"mean", st.mean}, {"std", st.std}, {"nonfinite", st.nonfinite}}.dump();
  if (Status s = write_checked_json(file, json); !s)
    return input_error(fmt::format("{}: its statistics cannot be kept: {}", source.string(), s.error().message));
  if (notes) notes->push_back(fmt::format("the full resolution's statistics computed and kept in {}", file.string()));
  return st;
}

}  // namespace interfero::io
