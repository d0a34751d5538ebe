#include <interfero/core/json.hpp>
#include <interfero/io/raw_sidecar.hpp>

#include "builtin_readers.hpp"

#include <nlohmann/json.hpp>

#include "samples.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <map>

namespace interfero::io {

Result<std::filesystem::path> sidecar_data_file(const std::string& text, const std::filesystem::path& sidecar) {
  auto parsed = parse_json(text);
  if (!parsed) return input_error(fmt::format("{}: the sidecar is {}", sidecar.string(), parsed.error().message));
  nlohmann::json j = std::move(parsed).value();
  if (!j.is_object() || !j.contains("raw")) return std::filesystem::path();
  if (!j["raw"].is_string()) return input_error(fmt::format("{}: $.raw must be a file name", sidecar.string()));
  return sidecar.parent_path() / j["raw"].get<std::string>();
}

namespace {
Result<scene::Volume> parse_raw(const std::string& text, std::span<const std::byte> data, const std::string& name,
                                const std::shared_ptr<const MappedFile>& mapping, const DecodeCache* cache);
}  // namespace

Result<scene::Volume> read_raw(const std::string& text, std::span<const std::byte> data, const std::string& name) {
  return parse_raw(text, data, name, nullptr, nullptr);
}

Result<scene::Volume> read_raw(const std::string& text, const std::shared_ptr<const MappedFile>& data, const std::string& name,
                               const DecodeCache* cache) {
  return parse_raw(text, data->bytes(), name, data, cache);
}

namespace {
Result<scene::Volume> parse_raw(const std::string& text, std::span<const std::byte> data, const std::string& name,
                                const std::shared_ptr<const MappedFile>& mapping, const DecodeCache* cache) {
  auto parsed = parse_json(text);
  if (!parsed) return input_error(fmt::format("{}: the sidecar is {}", name, parsed.error().message));
  nlohmann::json j = std::move(parsed).value();
  if (!j.is_object()) return input_error(fmt::format("{}: the sidecar must be a JSON object", name));
  for (const auto& [k, v] : j.items())
    if (k != "raw" && k != "dims" && k != "type" && k != "endian" && k != "spacing" && k != "unit" && k != "header_bytes")
      return input_error(fmt::format("{}: $.{}: unknown key in the sidecar", name, k));
  if (!j.contains("dims") || !j["dims"].is_array() || j["dims"].size() != 3)
    return input_error(fmt::format("{}: $.dims must be [nx, ny, nz]", name));
  scene::Volume v;
  for (int a = 0; a < 3; ++a) {
    const auto& d = j["dims"][a];
    if (!d.is_number_integer() || d.get<int64_t>() < 1 || d.get<int64_t>() > 1000000)
      return input_error(fmt::format("{}: $.dims[{}] must be a voxel count from 1 to 1000000", name, a));
    v.dims[a] = d.get<int64_t>();
  }
  static const std::map<std::string, detail::Sample> types = {
      {"uint8", detail::Sample::U8},   {"int8", detail::Sample::I8},   {"uint16", detail::Sample::U16},
      {"int16", detail::Sample::I16},  {"uint32", detail::Sample::U32}, {"int32", detail::Sample::I32},
      {"float32", detail::Sample::F32}, {"float64", detail::Sample::F64}};
  // Every value is type-checked before it is read (the fuzzer found `"type": 5` throwing).
  auto string_or = [&](const char* key, const std::string& fallback) -> Result<std::string> {
    if (!j.contains(key)) return fallback;
    if (!j[key].is_string()) return input_error(fmt::format("{}: $.{} must be a string", name, key));
    return j[key].get<std::string>();
  };
  IFO_TRY(type, string_or("type", ""));
  const auto t = types.find(type);
  if (t == types.end())
    return input_error(fmt::format("{}: $.type '{}' is not one of uint8 int8 uint16 int16 uint32 int32 float32 float64",
                                   name, type));
  IFO_TRY(endian, string_or("endian", "little"));
  if (endian != "little" && endian != "big") return input_error(fmt::format("{}: $.endian must be little or big", name));
  if (j.contains("spacing")) {
    const auto& s = j["spacing"];
    if (!s.is_array() || s.size() != 3) return input_error(fmt::format("{}: $.spacing must be [sx, sy, sz]", name));
    for (int a = 0; a < 3; ++a) {
      if (!s[a].is_number() || !(s[a].get<double>() > 0) || !std::isfinite(s[a].get<double>()))
        return input_error(fmt::format("{}: $.spacing[{}] must be a positive length", name, a));
      v.spacing[a] = s[a].get<double>();
    }
  }
  IFO_TRY(unit, string_or("unit", j.contains("spacing") ? "unit" : "voxel"));
  v.unit = unit;
  if (j.contains("header_bytes") && !j["header_bytes"].is_number_integer())
    return input_error(fmt::format("{}: $.header_bytes must be a whole number of bytes", name));
  const int64_t hb = j.contains("header_bytes") ? j["header_bytes"].get<int64_t>() : 0;
  if (hb < 0 || uint64_t(hb) > data.size()) return input_error(fmt::format("{}: $.header_bytes is beyond the data", name));
  const detail::Sample sample = t->second;
  const int bytes = detail::sample_bytes(sample);
  const uint64_t count = uint64_t(v.dims[0]) * uint64_t(v.dims[1]) * uint64_t(v.dims[2]);
  if (data.size() - uint64_t(hb) < count * uint64_t(bytes))
    return input_error(fmt::format("{}: {} data bytes, {}x{}x{} {} needs {}", name, data.size() - uint64_t(hb), v.dims[0],
                                   v.dims[1], v.dims[2], type, count * uint64_t(bytes)));
  const bool swap = (endian == "big") != (std::endian::native == std::endian::big);
  v.type = detail::voxel_type_for(sample, {});
  if (mapping && detail::usable_in_place(sample, swap, {}, uint64_t(hb))) {
    v.mapped = mapping;
    v.mapped_offset = size_t(hb);
    return v;
  }
  if (mapping && cache) {
    // Not usable as it lies (the other byte order, a type the engine converts): decoded a slice at a
    // time from the mapping into the decode cache, each slice's pages let go behind it, so memory
    // holds one slice whatever the volume's size.
    const uint64_t slice_values = uint64_t(v.dims[0]) * uint64_t(v.dims[1]);
    const SliceDecoder decode = [&, sample, swap](int64_t z, std::byte* out) -> Status {
      const uint64_t from = uint64_t(hb) + uint64_t(z) * slice_values * uint64_t(bytes);
      detail::decode_samples_to(out, v.type, data.data() + from, slice_values, sample, swap, {});
      mapping->release(size_t(from), size_t(slice_values * uint64_t(bytes)));
      return Ok{};
    };
    return (*cache)(v, decode, mapping->path());
  }
  v.data.resize(count * scene::voxel_type_size(v.type));
  detail::decode_samples(v, 0, data.data() + hb, count, sample, swap, {});
  return v;
}
}  // namespace

namespace {

// The data file of a sidecar: mapped when larger than map_above (the volume then refers to the
// mapping where its voxels can be used as they lie: read_raw; else decoded through the cache, keyed
// by the data and its sidecar), else read. Either way it is an input of the read.
Result<scene::Volume> read_raw_data(Source& s, const std::string& sidecar, const std::filesystem::path& sidecar_file,
                                    const std::filesystem::path& data_file) {
  std::error_code ec;
  const uint64_t size = std::filesystem::file_size(data_file, ec);
  if (!ec && s.options().map_above > 0 && size > s.options().map_above) {
    IFO_TRY(mapping, MappedFile::open(data_file));
    const DecodeCache cache = s.cache_keyed_by(sidecar_file);
    IFO_TRY(v, read_raw(sidecar, mapping, s.name(), &cache));
    s.info().data_files.push_back(data_file);
    s.note_mapped(data_file, size, v.mapped == mapping);
    return v;
  }
  IFO_TRY(data, s.read_file(data_file));
  return read_raw(sidecar, data, s.name());
}

bool opens_with_brace(const Source& s) { return !s.head().empty() && std::to_integer<char>(s.head()[0]) == '{'; }

}  // namespace

Reader raw_reader() {
  namespace fs = std::filesystem;
  return {"raw", "raw data with a JSON sidecar (the sidecar, or data with <file>.json beside it)", 0,
          [](const Source& s) {
            std::error_code ec;
            if (s.is_folder()) return Match::none;
            return opens_with_brace(s) || fs::exists(s.path().string() + ".json", ec) ? Match::strong : Match::none;
          },
          [](Source& s) -> Result<scene::Volume> {
            std::error_code ec;
            if (opens_with_brace(s)) {
              // The sidecar opened.
              IFO_TRY(bytes, s.content());
              const std::string text(reinterpret_cast<const char*>(bytes.data()), bytes.size());
              IFO_TRY(data_file, sidecar_data_file(text, s.path()));
              if (data_file.empty())
                return input_error(fmt::format("{}: a JSON sidecar needs \"raw\": the data file's name", s.name()));
              if (fs::equivalent(data_file, s.path(), ec))
                return input_error(fmt::format("{}: the sidecar names itself as data", s.name()));
              if (!fs::exists(data_file, ec))
                return input_error(fmt::format("{}: its data file {} does not exist", s.name(), data_file.string()));
              return read_raw_data(s, text, s.path(), data_file);
            }
            // The data opened, its sidecar beside it.
            const fs::path beside = s.path().string() + ".json";
            IFO_TRY(side, s.read_file(beside));
            const std::string text(reinterpret_cast<const char*>(side.data()), side.size());
            if (s.large() && !s.gzip()) {
              IFO_TRY(mapping, s.mapping());
              const DecodeCache cache = s.cache_keyed_by(beside);
              IFO_TRY(v, read_raw(text, mapping, s.name(), &cache));
              s.note_mapped(s.path(), s.size(), v.mapped == mapping);
              return v;
            }
            IFO_TRY(data, s.content());
            return read_raw(text, data, s.name());
          }};
}

}  // namespace interfero::io
