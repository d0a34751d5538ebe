#include <interfero/io/zarr.hpp>
#include "builtin_readers.hpp"

#include <interfero/io/decode_cache.hpp>
#include <interfero/io/volume_io.hpp>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <sstream>

#include "samples.hpp"
#include "zarr_rows.hpp"

namespace fs = std::filesystem;

namespace interfero::io {

namespace {

using json = nlohmann::json;

Result<json> read_json(const fs::path& file, const std::string& what) {
  std::error_code ec;
  const auto size = fs::file_size(file, ec);
  if (ec) return input_error(fmt::format("{}: cannot be read", file.string()));
  if (size > (1u << 24)) return input_error(fmt::format("{}: a {} of {} bytes is not metadata", file.string(), what, size));
  std::ifstream f(file);
  std::stringstream ss;
  ss << f.rdbuf();
  json j = json::parse(ss.str(), nullptr, false);
  if (j.is_discarded()) return input_error(fmt::format("{}: the {} is not JSON", file.string(), what));
  if (!j.is_object()) return input_error(fmt::format("{}: the {} is not a JSON object", file.string(), what));
  return j;
}

// An object's string member, or "" when it is absent or not a string (json::value would throw on
// a member of another type).
std::string text_of(const json& o, const char* key) {
  const auto it = o.find(key);
  return it != o.end() && it->is_string() ? it->get<std::string>() : std::string();
}

using detail::ArrayMeta;
using detail::ChunkRows;

// The fill value as one sample of the array's dtype in native order: an integer dtype's must be
// a whole number it holds (a fill that does not fit is an error, not a wrapped value); a float
// dtype's may be "NaN", "Infinity" or "-Infinity" as the spec writes them.
Result<std::array<std::byte, 8>> fill_sample(const json& f, detail::Sample s, const std::string& name) {
  using S = detail::Sample;
  std::array<std::byte, 8> out{};
  const bool is_float = s == S::F32 || s == S::F64;
  double d = 0;
  if (f.is_number()) d = f.get<double>();
  else if (is_float && f == "NaN") d = std::numeric_limits<double>::quiet_NaN();
  else if (is_float && f == "Infinity") d = std::numeric_limits<double>::infinity();
  else if (is_float && f == "-Infinity") d = -std::numeric_limits<double>::infinity();
  else return input_error(fmt::format("{}: fill_value {} is not a number of the array's dtype", name, f.dump()));
  auto put = [&]<class T>(T x) { std::memcpy(out.data(), &x, sizeof x); };
  if (s == S::F32) put(float(d));
  else if (s == S::F64) put(d);
  else {
    // (the exact integer where JSON has one: 2^64 - 1 is not a double)
    const bool whole = f.is_number_integer() || (std::isfinite(d) && d == std::floor(d));
    auto fits = [&]<class T>(T) {
      if (f.is_number_unsigned()) return f.get<uint64_t>() <= uint64_t(std::numeric_limits<T>::max());
      if (f.is_number_integer()) {
        const int64_t x = f.get<int64_t>();
        return x >= int64_t(std::numeric_limits<T>::min()) && (x < 0 || uint64_t(x) <= uint64_t(std::numeric_limits<T>::max()));
      }
      // (max + 1 is a power of two, exact in double)
      return d >= double(std::numeric_limits<T>::min()) && d < double(std::numeric_limits<T>::max()) + 1.0;
    };
    auto whole_as = [&]<class T>(T) -> T {
      if (f.is_number_unsigned()) return T(f.get<uint64_t>());
      if (f.is_number_integer()) return T(f.get<int64_t>());
      return T(d);
    };
    // One integer type: the fill put as it when it is a whole number that type holds.
    auto put_whole = [&]<class T>(T) {
      if (!whole || !fits(T{})) return false;
      put(whole_as(T{}));
      return true;
    };
    bool ok = false;
    switch (s) {
      case S::U8: ok = put_whole(uint8_t{}); break;
      case S::I8: ok = put_whole(int8_t{}); break;
      case S::U16: ok = put_whole(uint16_t{}); break;
      case S::I16: ok = put_whole(int16_t{}); break;
      case S::U32: ok = put_whole(uint32_t{}); break;
      case S::I32: ok = put_whole(int32_t{}); break;
      case S::U64: ok = put_whole(uint64_t{}); break;
      case S::I64: ok = put_whole(int64_t{}); break;
      default: break;
    }
    if (!ok) return input_error(fmt::format("{}: fill_value {} does not fit the array's integer dtype", name, f.dump()));
  }
  return out;
}

Result<ArrayMeta> parse_zarray(const fs::path& file) {
  const std::string name = file.string();
  IFO_TRY(j, read_json(file, ".zarray"));
  ArrayMeta m;
  if (!j.contains("zarr_format") || !j["zarr_format"].is_number_integer() || j["zarr_format"].get<int>() != 2)
    return input_error(fmt::format("{}: zarr_format must be 2 (Zarr v2)", name));
  auto ints = [&](const char* key, std::vector<int64_t>& out) -> Status {
    if (!j.contains(key) || !j[key].is_array() || j[key].empty() || j[key].size() > 5)
      return input_error(fmt::format("{}: '{}' must be a list of 1 to 5 sizes", name, key));
    for (const auto& v : j[key]) {
      if (!v.is_number_integer() || v.get<int64_t>() < 1 || v.get<int64_t>() > 1000000)
        return input_error(fmt::format("{}: '{}' holds {}, not a size from 1 to 1000000", name, key, v.dump()));
      out.push_back(v.get<int64_t>());
    }
    return Ok{};
  };
  IFO_TRY_STATUS(ints("shape", m.shape));
  IFO_TRY_STATUS(ints("chunks", m.chunks));
  if (m.chunks.size() != m.shape.size())
    return input_error(fmt::format("{}: 'chunks' has {} sizes for a {}-D shape", name, m.chunks.size(), m.shape.size()));
  // (five sizes of up to 10^6 overflow 64 bits: the product stops growing at 2^31, past any bound)
  uint64_t chunk_voxels = 1;
  for (auto c : m.chunks) chunk_voxels = std::min<uint64_t>(chunk_voxels * uint64_t(c), uint64_t(1) << 31);
  if (!j.contains("dtype") || !j["dtype"].is_string()) return input_error(fmt::format("{}: no 'dtype' string", name));
  const std::string dt = j["dtype"].get<std::string>();
  using S = detail::Sample;
  static const std::pair<const char*, S> kinds[] = {{"u1", S::U8},  {"i1", S::I8},  {"u2", S::U16}, {"i2", S::I16},
                                                    {"u4", S::U32}, {"i4", S::I32}, {"u8", S::U64}, {"i8", S::I64},
                                                    {"f4", S::F32}, {"f8", S::F64}};
  bool known = false;
  if (dt.size() == 3 && (dt[0] == '<' || dt[0] == '>' || dt[0] == '|'))
    for (const auto& [k, s] : kinds)
      if (dt.substr(1) == k) m.sample = s, known = true;
  if (!known)
    return input_error(fmt::format("{}: dtype '{}' is not one Interfero reads (u1 i1 u2 i2 u4 i4 u8 i8 f4 f8, with < > or |)",
                                   name, dt));
  // (real chunks are a few MiB; one is decoded whole at a time)
  if (chunk_voxels * uint64_t(detail::sample_bytes(m.sample)) > (uint64_t(1) << 30))
    return input_error(fmt::format("{}: chunks of {} are more than 1 GiB", name, dt));
  m.swap = detail::sample_bytes(m.sample) > 1 && ((dt[0] == '>') != (std::endian::native == std::endian::big)) && dt[0] != '|';
  if (j.contains("order")) {
    if (j["order"] == "F") m.fortran = true;
    else if (j["order"] != "C") return input_error(fmt::format("{}: order {} is neither \"C\" nor \"F\"", name, j["order"].dump()));
  }
  if (j.contains("filters") && !j["filters"].is_null() && !(j["filters"].is_array() && j["filters"].empty()))
    return input_error(fmt::format("{}: filters {} are not supported", name, j["filters"].dump()));
  if (j.contains("compressor")) {
    IFO_TRY(c, detail::parse_zarr_compressor(j["compressor"], name));
    m.compressor = std::move(c);
  }
  if (j.contains("dimension_separator")) {
    if (j["dimension_separator"] != "." && j["dimension_separator"] != "/")
      return input_error(fmt::format("{}: dimension_separator {} is neither \".\" nor \"/\"", name, j["dimension_separator"].dump()));
    m.separator = j["dimension_separator"].get<std::string>();
  }
  if (j.contains("fill_value") && !j["fill_value"].is_null()) {
    IFO_TRY(f, fill_sample(j["fill_value"], m.sample, name));
    m.fill = f;
    m.has_fill = true;
  }
  return m;
}

std::string unit_of(const std::string& u) {
  if (u == "micrometer") return "um";
  if (u == "nanometer") return "nm";
  if (u == "millimeter") return "mm";
  if (u == "angstrom") return "angstrom";
  if (u == "meter") return "m";
  return u.empty() ? "unit" : u;
}

}  // namespace

std::vector<uint64_t> zarr_level_bytes(const fs::path& dir) {
  std::vector<fs::path> arrays;
  std::error_code ec;
  if (fs::is_regular_file(dir / ".zarray", ec)) {
    arrays.push_back(dir);
  } else if (auto attrs = read_json(dir / ".zattrs", ".zattrs"); attrs && attrs->contains("multiscales") &&
                                                                    (*attrs)["multiscales"].is_array() &&
                                                                    !(*attrs)["multiscales"].empty()) {
    const auto& ms = (*attrs)["multiscales"][0];
    if (ms.is_object() && ms.contains("datasets") && ms["datasets"].is_array())
      for (const auto& d : ms["datasets"]) {
        if (!d.is_object() || !d.contains("path") || !d["path"].is_string()) return {};
        const std::string p = d["path"].get<std::string>();
        if (p.empty() || p.find("..") != std::string::npos || p.front() == '/') return {};
        arrays.push_back(dir / p);
      }
  }
  std::vector<uint64_t> bytes;
  for (const auto& a : arrays) {
    auto m = parse_zarray(a / ".zarray");
    if (!m || m->shape.size() < 2) return {};
    const size_t nd = m->shape.size();
    uint64_t n = uint64_t(m->shape[nd - 1]) * uint64_t(m->shape[nd - 2]) * (nd >= 3 ? uint64_t(m->shape[nd - 3]) : 1);
    bytes.push_back(n * scene::voxel_type_size(detail::voxel_type_for(m->sample, {})));
  }
  return bytes;
}

bool looks_like_zarr(const fs::path& dir) {
  std::error_code ec;
  return fs::is_regular_file(dir / ".zarray", ec) || fs::is_regular_file(dir / ".zattrs", ec);
}

Result<scene::Volume> read_zarr(const fs::path& dir, const VolumeReadOptions& options, ZarrInfo* info_out) {
  const int level = options.level, time = options.time, channel = options.channel;
  const std::string name = dir.string();
  ZarrInfo info;
  fs::path array_dir = dir;
  std::vector<double> scale;
  std::string unit;
  std::error_code ec;
  if (fs::is_regular_file(dir / ".zattrs", ec) && !fs::is_regular_file(dir / ".zarray", ec)) {
    IFO_TRY(attrs, read_json(dir / ".zattrs", ".zattrs"));
    if (!attrs.contains("multiscales") || !attrs["multiscales"].is_array() || attrs["multiscales"].empty())
      return input_error(fmt::format("{}: a Zarr group without 'multiscales' (not an OME-Zarr image)", name));
    const auto& ms = attrs["multiscales"][0];
    if (!ms.is_object() || !ms.contains("datasets") || !ms["datasets"].is_array() || ms["datasets"].empty())
      return input_error(fmt::format("{}: multiscales[0] has no datasets", name));
    info.ome = true;
    info.levels = int(ms["datasets"].size());
    if (level < 0 || level >= info.levels)
      return input_error(fmt::format("{}: level {}: the store has levels 0 to {}", name, level, info.levels - 1));
    if (ms.contains("axes") && ms["axes"].is_array())
      for (const auto& a : ms["axes"]) {
        if (a.is_string()) info.axes.push_back(a.get<std::string>());
        else if (a.is_object() && a.contains("name") && a["name"].is_string()) {
          info.axes.push_back(a["name"].get<std::string>());
          if (a.contains("unit") && a["unit"].is_string() && text_of(a, "type") == "space") unit = a["unit"].get<std::string>();
        } else {
          return input_error(fmt::format("{}: multiscales[0].axes holds {}, not an axis", name, a.dump()));
        }
      }
    const auto& ds = ms["datasets"][size_t(level)];
    if (!ds.is_object() || !ds.contains("path") || !ds["path"].is_string())
      return input_error(fmt::format("{}: multiscales[0].datasets[{}] has no path", name, level));
    const std::string path = ds["path"].get<std::string>();
    if (path.empty() || path.find("..") != std::string::npos || path.front() == '/')
      return input_error(fmt::format("{}: dataset path '{}' leaves the store", name, path));
    array_dir = dir / path;
    if (ds.contains("coordinateTransformations") && ds["coordinateTransformations"].is_array())
      for (const auto& t : ds["coordinateTransformations"])
        if (t.is_object() && text_of(t, "type") == "scale" && t.contains("scale") && t["scale"].is_array())
          for (const auto& s : t["scale"]) {
            if (!s.is_number() || !(s.get<double>() > 0) || !std::isfinite(s.get<double>()))
              return input_error(fmt::format("{}: a scale of {} is not a positive length", name, s.dump()));
            scale.push_back(s.get<double>());
          }
    info.level = level;
  } else if (level != 0) {
    return input_error(fmt::format("{}: level {}: a bare Zarr array has one level", name, level));
  }
  if (!fs::is_regular_file(array_dir / ".zarray", ec))
    return input_error(fmt::format("{}: no .zarray in {}", name, array_dir.string()));
  IFO_TRY(m, parse_zarray(array_dir / ".zarray"));
  const size_t nd = m.shape.size();
  if (info.axes.empty()) {
    static const char* names[] = {"t", "c", "z", "y", "x"};
    if (nd < 2 || nd > 3) return input_error(fmt::format("{}: a {}-D array without OME axes (2-D or 3-D: [z,] y, x)", name, nd));
    for (size_t a = 5 - nd; a < 5; ++a) info.axes.push_back(names[a]);
  }
  if (info.axes.size() != nd)
    return input_error(fmt::format("{}: {} axes for a {}-D array", name, info.axes.size(), nd));
  if (!scale.empty() && scale.size() != nd)
    return input_error(fmt::format("{}: a scale of {} values for a {}-D array", name, scale.size(), nd));
  // The spatial axes last, in z, y, x order (NGFF 0.4); a t and a c axis before them.
  int ax_x = -1, ax_y = -1, ax_z = -1, ax_t = -1, ax_c = -1;
  for (size_t a = 0; a < nd; ++a) {
    const std::string& n = info.axes[a];
    int* slot = n == "x" ? &ax_x : n == "y" ? &ax_y : n == "z" ? &ax_z : n == "t" ? &ax_t : n == "c" ? &ax_c : nullptr;
    if (!slot || *slot >= 0) return input_error(fmt::format("{}: axis '{}' is not one of t, c, z, y, x once each", name, n));
    *slot = int(a);
  }
  if (ax_x != int(nd) - 1 || ax_y != int(nd) - 2 || (ax_z >= 0 && ax_z != int(nd) - 3))
    return input_error(fmt::format("{}: the axes must end in [z,] y, x", name));
  const int t_index = time < 0 ? 0 : time, c_index = channel < 0 ? 0 : channel;
  if (ax_t >= 0 && t_index >= m.shape[size_t(ax_t)])
    return input_error(fmt::format("{}: --time {}: the store has {} time points", name, t_index, m.shape[size_t(ax_t)]));
  if (ax_c >= 0 && c_index >= m.shape[size_t(ax_c)])
    return input_error(fmt::format("{}: --channel {}: the store has {} channels", name, c_index, m.shape[size_t(ax_c)]));
  if (ax_t < 0 && time > 0) return input_error(fmt::format("{}: --time {}: the store has no t axis", name, time));
  if (ax_c < 0 && channel > 0) return input_error(fmt::format("{}: --channel {}: the store has no c axis", name, channel));

  scene::Volume v;
  v.dims = {m.shape[size_t(ax_x)], m.shape[size_t(ax_y)], ax_z >= 0 ? m.shape[size_t(ax_z)] : 1};
  v.type = detail::voxel_type_for(m.sample, {});
  if (!scale.empty()) {
    v.spacing = {scale[size_t(ax_x)], scale[size_t(ax_y)], ax_z >= 0 ? scale[size_t(ax_z)] : scale[size_t(ax_x)]};
    v.unit = unit_of(unit);
  }
  ChunkRows rows(m, array_dir, name, ax_x, ax_y, ax_z, ax_t, ax_c, t_index, c_index, v);
  const uint64_t slice = uint64_t(v.dims[0]) * uint64_t(v.dims[1]) * scene::voxel_type_size(v.type);
  const uint64_t bytes = slice * uint64_t(v.dims[2]);
  info.compressor = m.compressor.label;
  const std::string what = info.ome ? fmt::format("OME-Zarr level {} of {}", info.level, info.levels) : "a Zarr array";
  if (options.map_above > 0 && bytes > options.map_above) {
    // Larger than the budget: decoded one row of chunks (a chunk's depth of slices) at a time into
    // the decode cache and mapped from there (io/decode_cache.hpp), so memory holds one row, and the
    // next open maps the cache at once. The cache is keyed by the store, the level, t and c, and a
    // hash of the metadata's and every selected chunk's name, size and modification time (a
    // rewritten chunk or `.zarray` is decoded again).
    // (bounded first: a hostile shape is refused before a chunk is listed or a byte written)
    const fs::path cache_dir = options.cache_dir.empty() ? default_cache_dir() : options.cache_dir;
    IFO_TRY_STATUS(check_cache_room(cache_dir, bytes, name));
    IFO_TRY(key, rows.fingerprint());
    const std::string tag = fmt::format("L{}.t{}c{}.{:016x}", info.level, t_index, c_index, key);
    std::vector<std::byte> row;
    const SliceDecoder decode = [&](int64_t z, std::byte* out) -> Status {
      const int64_t depth = rows.depth();
      if (z % depth == 0) {
        row.resize(size_t(slice * uint64_t(rows.slices(z / depth))));
        IFO_TRY_STATUS(rows.decode(z / depth, row));
      }
      std::memcpy(out, row.data() + uint64_t(z % depth) * slice, slice);
      return Ok{};
    };
    scene::Volume geometry = v;
    IFO_TRY(mapped, decode_through_cache(CacheKey{{dir}, {}}, std::move(geometry), decode, cache_dir, &info.notes, tag));
    info.notes.insert(info.notes.begin(),
                      rows.read + rows.missing > 0
                          ? fmt::format("{}: {:.0f} MiB of voxels, {} chunks read a row at a time, {} missing (the fill value), {}",
                                        what, double(bytes) / (1 << 20), rows.read, rows.missing, info.compressor)
                          : fmt::format("{}: {:.0f} MiB of voxels, {}", what, double(bytes) / (1 << 20), info.compressor));
    if (info_out) *info_out = info;
    return mapped;
  }
  // (missing chunks may make a large volume of fill from a small store: bounded by this machine)
  if (bytes > 2 * VolumeReadOptions::default_map_above())
    return input_error(fmt::format("{}: {:.0f} MB of voxels is more than this machine's memory", name, double(bytes) / 1e6));
  v.data.resize(bytes);
  for (int64_t r = 0; r * rows.depth() < v.dims[2]; ++r)
    IFO_TRY_STATUS(rows.decode(r, std::span(v.data.data() + uint64_t(r * rows.depth()) * slice, uint64_t(rows.slices(r)) * slice)));
  info.notes.push_back(fmt::format("{}: {} chunks read, {} missing (the fill value), {}", what, rows.read, rows.missing,
                                   info.compressor));
  if (info_out) *info_out = info;
  return v;
}

Reader zarr_reader() {
  return {"Zarr", "a Zarr or OME-Zarr store", kChannel | kLevel | kTime,
          [](const Source& s) { return s.is_folder() && looks_like_zarr(s.path()) ? Match::strong : Match::none; },
          [](Source& s) -> Result<scene::Volume> {
            ZarrInfo zi;
            IFO_TRY(v, read_zarr(s.path(), s.options(), &zi));
            s.info().format = zi.ome ? "OME-Zarr" : "Zarr";
            s.info().notes = zi.notes;
            return v;
          }};
}

}  // namespace interfero::io
