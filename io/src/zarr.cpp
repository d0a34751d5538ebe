#include <interfero/io/zarr.hpp>

#include <interfero/io/volume_io.hpp>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <sstream>

#include "samples.hpp"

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

struct ArrayMeta {
  std::vector<int64_t> shape, chunks;
  detail::Sample sample = detail::Sample::U8;
  bool swap = false;
  bool fortran = false;
  std::string compressor = "none";
  std::string separator = ".";
  bool has_fill = false;
  double fill = 0;
};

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
  uint64_t chunk_voxels = 1;
  for (auto c : m.chunks) chunk_voxels *= uint64_t(c);
  if (chunk_voxels > (uint64_t(1) << 31)) return input_error(fmt::format("{}: chunks of {} values are too large", name, chunk_voxels));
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
  m.swap = detail::sample_bytes(m.sample) > 1 && ((dt[0] == '>') != (std::endian::native == std::endian::big)) && dt[0] != '|';
  if (j.contains("order")) {
    if (j["order"] == "F") m.fortran = true;
    else if (j["order"] != "C") return input_error(fmt::format("{}: order {} is neither \"C\" nor \"F\"", name, j["order"].dump()));
  }
  if (j.contains("filters") && !j["filters"].is_null() && !(j["filters"].is_array() && j["filters"].empty()))
    return input_error(fmt::format("{}: filters {} are not supported", name, j["filters"].dump()));
  if (j.contains("compressor") && !j["compressor"].is_null()) {
    const auto& c = j["compressor"];
    if (!c.is_object() || !c.contains("id") || !c["id"].is_string())
      return input_error(fmt::format("{}: the compressor {} has no 'id'", name, c.dump()));
    m.compressor = c["id"].get<std::string>();
    if (m.compressor != "zlib" && m.compressor != "gzip")
      return input_error(fmt::format("{}: the compressor '{}' is not supported yet (none, zlib, gzip)", name, m.compressor));
  }
  if (j.contains("dimension_separator")) {
    if (j["dimension_separator"] != "." && j["dimension_separator"] != "/")
      return input_error(fmt::format("{}: dimension_separator {} is neither \".\" nor \"/\"", name, j["dimension_separator"].dump()));
    m.separator = j["dimension_separator"].get<std::string>();
  }
  if (j.contains("fill_value") && !j["fill_value"].is_null()) {
    const auto& f = j["fill_value"];
    m.has_fill = true;
    if (f.is_number()) m.fill = f.get<double>();
    else if (f == "NaN") m.fill = std::numeric_limits<double>::quiet_NaN();
    else if (f == "Infinity") m.fill = std::numeric_limits<double>::infinity();
    else if (f == "-Infinity") m.fill = -std::numeric_limits<double>::infinity();
    else return input_error(fmt::format("{}: fill_value {} is not a number", name, f.dump()));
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

// One value to the volume's type at voxel index i.
void store(scene::Volume& v, uint64_t i, double value) {
  switch (v.type) {
    case scene::VoxelType::U8: v.data[i] = std::byte(uint8_t(value)); break;
    case scene::VoxelType::U16: {
      const uint16_t x = uint16_t(value);
      std::memcpy(v.data.data() + 2 * i, &x, 2);
      break;
    }
    case scene::VoxelType::F32: {
      const float x = float(value);
      std::memcpy(v.data.data() + 4 * i, &x, 4);
      break;
    }
  }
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

Result<scene::Volume> read_zarr(const fs::path& dir, int level, int time, int channel, ZarrInfo* info_out) {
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
          if (a.contains("unit") && a["unit"].is_string() && a.value("type", "") == "space") unit = a["unit"].get<std::string>();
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
        if (t.is_object() && t.value("type", "") == "scale" && t.contains("scale") && t["scale"].is_array())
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
  // Missing chunks may make a large volume of fill from a small store: bounded by this machine.
  const uint64_t bytes = v.voxel_count() * scene::voxel_type_size(v.type);
  if (bytes > 2 * VolumeReadOptions::default_map_above())
    return input_error(fmt::format("{}: {:.0f} MB of voxels is more than this machine's memory (Zarr stores are read "
                                   "whole for now)",
                                   name, double(bytes) / 1e6));
  v.data.resize(bytes);
  if (m.has_fill) {
    for (uint64_t i = 0; i < v.voxel_count(); ++i) store(v, i, m.fill);
  }
  // Every chunk that holds the selected t and c: decoded, its values placed.
  const int sb = detail::sample_bytes(m.sample);
  uint64_t chunk_voxels = 1;
  for (auto c : m.chunks) chunk_voxels *= uint64_t(c);
  const uint64_t chunk_bytes = chunk_voxels * uint64_t(sb);
  std::vector<int64_t> grid(nd), first(nd), last(nd);
  for (size_t a = 0; a < nd; ++a) {
    grid[a] = (m.shape[a] + m.chunks[a] - 1) / m.chunks[a];
    first[a] = 0;
    last[a] = grid[a] - 1;
  }
  if (ax_t >= 0) first[size_t(ax_t)] = last[size_t(ax_t)] = t_index / m.chunks[size_t(ax_t)];
  if (ax_c >= 0) first[size_t(ax_c)] = last[size_t(ax_c)] = c_index / m.chunks[size_t(ax_c)];
  std::vector<int64_t> at = first;
  size_t missing = 0, read = 0;
  std::vector<std::byte> decoded(chunk_bytes);
  std::vector<int64_t> e(nd);
  for (;;) {
    std::string key;
    for (size_t a = 0; a < nd; ++a) key += (a ? m.separator : "") + std::to_string(at[a]);
    const fs::path chunk = array_dir / key;
    if (fs::is_regular_file(chunk, ec)) {
      std::ifstream f(chunk, std::ios::binary);
      std::vector<char> raw((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
      const std::span<const std::byte> in(reinterpret_cast<const std::byte*>(raw.data()), raw.size());
      if (m.compressor == "none") {
        if (raw.size() != chunk_bytes)
          return input_error(fmt::format("{}: chunk {} holds {} bytes where {} are needed", name, key, raw.size(), chunk_bytes));
        std::memcpy(decoded.data(), raw.data(), chunk_bytes);
      } else {
        IFO_TRY(plain, inflate_bounded(in, chunk_bytes + 1, fmt::format("{}: chunk {}", name, key), false));
        if (plain.size() != chunk_bytes)
          return input_error(fmt::format("{}: chunk {} decodes to {} bytes where {} are needed", name, key, plain.size(), chunk_bytes));
        std::memcpy(decoded.data(), plain.data(), chunk_bytes);
      }
      ++read;
      // Each of the chunk's values inside the array and on the selected t and c.
      for (uint64_t k = 0; k < chunk_voxels; ++k) {
        uint64_t rest = k;
        // C order: the last index fastest; F order: the first.
        for (size_t s = 0; s < nd; ++s) {
          const size_t a = m.fortran ? s : nd - 1 - s;
          e[a] = int64_t(rest % uint64_t(m.chunks[a]));
          rest /= uint64_t(m.chunks[a]);
        }
        bool inside = true;
        int64_t g[5] = {};
        for (size_t a = 0; a < nd && inside; ++a) {
          g[a] = at[a] * m.chunks[a] + e[a];
          inside = g[a] < m.shape[a];
        }
        if (!inside || (ax_t >= 0 && g[ax_t] != t_index) || (ax_c >= 0 && g[ax_c] != c_index)) continue;
        const uint64_t x = uint64_t(g[ax_x]), y = uint64_t(g[ax_y]), z = ax_z >= 0 ? uint64_t(g[ax_z]) : 0;
        const uint64_t i = (z * uint64_t(v.dims[1]) + y) * uint64_t(v.dims[0]) + x;
        detail::decode_samples_to(v.data.data() + i * scene::voxel_type_size(v.type), v.type,
                                  decoded.data() + k * uint64_t(sb), 1, m.sample, m.swap, {});
      }
    } else {
      if (!m.has_fill) return input_error(fmt::format("{}: chunk {} is missing and the fill value is null", name, key));
      ++missing;
    }
    // The next chunk, the last axis fastest.
    size_t a = nd;
    while (a > 0) {
      --a;
      if (++at[a] <= last[a]) break;
      at[a] = first[a];
      if (a == 0) {
        a = nd + 1;
        break;
      }
    }
    if (a == nd + 1) break;
  }
  info.compressor = m.compressor;
  info.notes.push_back(fmt::format("{}: {} chunks read, {} missing (the fill value), {}",
                                   info.ome ? fmt::format("OME-Zarr level {} of {}", info.level, info.levels) : "a Zarr array",
                                   read, missing, m.compressor));
  if (info_out) *info_out = info;
  return v;
}

}  // namespace interfero::io
