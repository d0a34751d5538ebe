#include <interfero/core/parse_number.hpp>
#include "builtin_readers.hpp"
#include <interfero/io/nrrd.hpp>

#include <interfero/core/atomic_file.hpp>
#include <interfero/core/mapped_file.hpp>

#include "byte_stream.hpp"
#include "mapped_note.hpp"
#include "samples.hpp"

#include <zlib.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <fstream>
#include <map>
#include <memory>
#include <sstream>

namespace interfero::io {

namespace fs = std::filesystem;

namespace {

std::string trim(std::string s) {
  auto b = s.find_first_not_of(" \t\r");
  auto e = s.find_last_not_of(" \t\r");
  return b == std::string::npos ? "" : s.substr(b, e - b + 1);
}

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return char(std::tolower(c)); });
  return s;
}

struct TypeInfo {
  int bytes;
  bool is_float, is_signed;
};

bool parse_type(const std::string& t, TypeInfo& info) {
  static const std::map<std::string, TypeInfo> types = {
      {"uchar", {1, false, false}},  {"unsigned char", {1, false, false}}, {"uint8", {1, false, false}},
      {"uint8_t", {1, false, false}}, {"signed char", {1, false, true}},  {"int8", {1, false, true}},
      {"int8_t", {1, false, true}},   {"short", {2, false, true}},        {"short int", {2, false, true}},
      {"signed short", {2, false, true}}, {"signed short int", {2, false, true}}, {"int16", {2, false, true}},
      {"int16_t", {2, false, true}},  {"ushort", {2, false, false}},      {"unsigned short", {2, false, false}},
      {"unsigned short int", {2, false, false}}, {"uint16", {2, false, false}}, {"uint16_t", {2, false, false}},
      {"int", {4, false, true}},      {"signed int", {4, false, true}},   {"int32", {4, false, true}},
      {"int32_t", {4, false, true}},  {"uint", {4, false, false}},        {"unsigned int", {4, false, false}},
      {"uint32", {4, false, false}},  {"uint32_t", {4, false, false}},    {"float", {4, true, true}},
      {"double", {8, true, true}}};
  auto it = types.find(lower(t));
  if (it == types.end()) return false;
  info = it->second;
  return true;
}

Result<std::vector<double>> parse_numbers(const std::string& s, size_t n, const std::string& what) {
  std::istringstream in(s);
  std::vector<double> out;
  double d;
  while (in >> d) out.push_back(d);
  if (out.size() != n) return input_error(fmt::format("{} needs {} numbers, got '{}'", what, n, s));
  return out;
}

// "(a,b,c) (d,e,f) (g,h,i)" -> the length of each vector.
// The lengths of the first `n` space directions (each of 2 or 3 components: a 2-D image's space
// may be 2-D or 3-D).
Result<std::array<double, 3>> parse_space_directions(const std::string& s, int n) {
  std::array<double, 3> len{1, 1, 1};
  size_t pos = 0;
  for (int a = 0; a < n; ++a) {
    size_t open = s.find('(', pos), close = s.find(')', open);
    if (open == std::string::npos || close == std::string::npos)
      return input_error(fmt::format("space directions '{}' must hold {} vectors", s, n));
    std::string inner = s.substr(open + 1, close - open - 1);
    std::replace(inner.begin(), inner.end(), ',', ' ');
    auto v = parse_numbers(inner, 3, "a space direction");
    if (!v) v = parse_numbers(inner, 2, "a space direction");
    if (!v) return v.error();
    double sum = 0;
    for (double c : v.value()) sum += c * c;
    len[a] = std::sqrt(sum);
    pos = close + 1;
  }
  return len;
}

Result<ByteBuffer> gunzip(const ByteBuffer& in, uint64_t expected, const std::string& what) {
  ByteBuffer out(expected);
  z_stream zs{};
  if (inflateInit2(&zs, 15 + 32) != Z_OK) return internal_error("zlib init failed");
  zs.next_in = reinterpret_cast<Bytef*>(const_cast<std::byte*>(in.data()));
  zs.avail_in = uInt(std::min<size_t>(in.size(), UINT32_MAX));
  uint64_t produced = 0;
  int rc = Z_OK;
  while (produced < expected) {
    zs.next_out = reinterpret_cast<Bytef*>(out.data() + produced);
    const uint64_t chunk = std::min<uint64_t>(expected - produced, 1u << 30);
    zs.avail_out = uInt(chunk);
    rc = inflate(&zs, Z_NO_FLUSH);
    produced += chunk - zs.avail_out;
    if (rc == Z_STREAM_END) break;
    if (rc != Z_OK) {
      inflateEnd(&zs);
      return input_error(fmt::format("{}: the gzip data is corrupt ({})", what, zs.msg ? zs.msg : "inflate failed"));
    }
  }
  inflateEnd(&zs);
  if (produced < expected)
    return input_error(fmt::format("{}: the gzip data holds {} bytes, the header promises {}", what, produced, expected));
  return out;
}

}  // namespace

Result<scene::Volume> read_nrrd(const fs::path& file, ReadProgress* progress, std::vector<std::string>* notes,
                                uint64_t map_above, const DecodeCache* cache) {
  const std::string name = file.string();
  std::ifstream f(file, std::ios::binary);
  if (!f) return input_error(fmt::format("{}: cannot be opened", name));
  std::string line;
  if (!std::getline(f, line) || line.rfind("NRRD000", 0) != 0)
    return input_error(fmt::format("{}: not a NRRD file (no NRRD000x magic)", name));

  std::map<std::string, std::string> fields;
  size_t header_lines = 1;
  bool blank_seen = false;
  while (std::getline(f, line)) {
    if (++header_lines > 4096) return input_error(fmt::format("{}: the NRRD header does not end", name));
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty()) {
      blank_seen = true;
      break;
    }
    if (line[0] == '#') continue;
    const auto colon = line.find(": ");
    if (colon == std::string::npos) {
      if (line.find(":=") != std::string::npos) continue;  // key/value comments
      return input_error(fmt::format("{}: header line {} is not 'field: value': '{}'", name, header_lines, line));
    }
    fields[lower(trim(line.substr(0, colon)))] = trim(line.substr(colon + 2));
  }
  auto need = [&](const char* k) -> Result<std::string> {
    auto it = fields.find(k);
    if (it == fields.end()) return input_error(fmt::format("{}: the NRRD header has no '{}' field", name, k));
    return it->second;
  };
  IFO_TRY(type_s, need("type"));
  IFO_TRY(dim_s, need("dimension"));
  IFO_TRY(sizes_s, need("sizes"));
  IFO_TRY(enc_s, need("encoding"));
  TypeInfo ti{};
  if (!parse_type(type_s, ti)) return input_error(fmt::format("{}: NRRD type '{}' is not supported", name, type_s));
  const auto dim_n = parse_integer(dim_s);
  if (!dim_n) return input_error(fmt::format("{}: dimension '{}' is not a number", name, dim_s));
  const long long dim = *dim_n;
  if (dim != 3 && dim != 2)
    return input_error(fmt::format("{}: a {}-dimensional NRRD; Interfero reads 2-D scalar images and 3-D scalar volumes",
                                   name, dim));
  IFO_TRY(sizes, parse_numbers(sizes_s, size_t(dim), fmt::format("{}: sizes", name)));
  std::array<int64_t, 3> dims{1, 1, 1};
  for (int a = 0; a < dim; ++a) {
    if (!(sizes[a] >= 1) || sizes[a] != std::floor(sizes[a]) || sizes[a] > 1e6)
      return input_error(fmt::format("{}: size {} along {} is not a valid voxel count", name, sizes[a], "xyz"[a]));
    dims[a] = int64_t(sizes[a]);
  }
  const std::string enc = lower(enc_s);
  if (enc != "raw" && enc != "gzip" && enc != "gz")
    return input_error(fmt::format("{}: NRRD encoding '{}' is not supported (raw, gzip)", name, enc_s));
  bool big_endian = false;
  if (ti.bytes > 1) {
    auto it = fields.find("endian");
    if (it == fields.end()) return input_error(fmt::format("{}: a multi-byte NRRD needs an 'endian' field", name));
    const std::string e = lower(it->second);
    if (e != "little" && e != "big") return input_error(fmt::format("{}: endian '{}' is neither little nor big", name, it->second));
    big_endian = e == "big";
  }

  scene::Volume v;
  v.dims = dims;
  if (auto it = fields.find("spacings"); it != fields.end()) {
    IFO_TRY(sp, parse_numbers(it->second, size_t(dim), fmt::format("{}: spacings", name)));
    for (int a = 0; a < dim; ++a) v.spacing[a] = sp[a];
  } else if (auto it2 = fields.find("space directions"); it2 != fields.end()) {
    auto len = parse_space_directions(it2->second, dim);
    if (!len) return input_error(fmt::format("{}: {}", name, len.error().message));
    v.spacing = len.value();
  }
  if (dim == 2) {
    v.spacing[2] = v.spacing[0];  // one voxel thick, as thick as a pixel is wide
    if (notes)
      notes->push_back(fmt::format("a 2-D image, read as a one-slice volume ({}x{}x1, z spacing = x spacing)", dims[0], dims[1]));
  }
  if (auto it = fields.find("space units"); it != fields.end()) {
    std::string u = it->second;
    auto q1 = u.find('"'), q2 = q1 == std::string::npos ? q1 : u.find('"', q1 + 1);
    if (q2 != std::string::npos) v.unit = u.substr(q1 + 1, q2 - q1 - 1);
  } else if (auto it3 = fields.find("units"); it3 != fields.end()) {
    std::string u = it3->second;
    auto q1 = u.find('"'), q2 = q1 == std::string::npos ? q1 : u.find('"', q1 + 1);
    if (q2 != std::string::npos) v.unit = u.substr(q1 + 1, q2 - q1 - 1);
  }
  if (fields.count("spacings") || fields.count("space directions")) {
    if (v.unit == "voxel") v.unit = "unit";  // spaced, but the file does not say in what
  }
  for (int a = 0; a < 3; ++a)
    if (!(v.spacing[a] > 0) || !std::isfinite(v.spacing[a]))
      return input_error(fmt::format("{}: spacing {} along {} must be a positive length", name, v.spacing[a], "xyz"[a]));

  const uint64_t count = uint64_t(dims[0]) * uint64_t(dims[1]) * uint64_t(dims[2]);
  const uint64_t bytes = count * uint64_t(ti.bytes);

  // Locate the data: attached after the blank line, or in a detached file.
  ByteBuffer raw;
  fs::path data_path = file;
  uint64_t data_offset = 0;
  if (auto it = fields.find("data file"); it != fields.end() || fields.count("datafile")) {
    std::string df = it != fields.end() ? it->second : fields["datafile"];
    if (df.rfind("LIST", 0) == 0 || df.find('%') != std::string::npos)
      return input_error(fmt::format("{}: multi-file NRRD data ('{}') is not supported", name, df));
    data_path = fs::path(df).is_absolute() ? fs::path(df) : file.parent_path() / df;
  } else {
    if (!blank_seen) return input_error(fmt::format("{}: the NRRD header has no data after it", name));
    data_offset = uint64_t(f.tellg());
  }
  std::ifstream d(data_path, std::ios::binary);
  if (!d) return input_error(fmt::format("{}: its data file {} cannot be opened", name, data_path.string()));
  d.seekg(0, std::ios::end);
  const uint64_t file_size = uint64_t(d.tellg());
  if (file_size < data_offset) return input_error(fmt::format("{}: truncated", name));
  uint64_t available = file_size - data_offset;
  if (auto it = fields.find("byte skip"); it != fields.end()) {
    const auto skip_n = parse_integer(it->second);
    if (!skip_n) return input_error(fmt::format("{}: byte skip '{}' is not a number", name, it->second));
    const long long skip = *skip_n;
    if (skip == -1 && enc == "raw") {
      if (available < bytes) return input_error(fmt::format("{}: truncated: {} data bytes, {} needed", name, available, bytes));
      data_offset += available - bytes;
      available = bytes;
    } else if (skip >= 0 && uint64_t(skip) <= available) {
      data_offset += uint64_t(skip);
      available -= uint64_t(skip);
    } else {
      return input_error(fmt::format("{}: byte skip {} is beyond the data", name, skip));
    }
  }
  if (enc == "raw" && available < bytes)
    return input_error(fmt::format("{}: truncated: {} data bytes where {}x{}x{} {} needs {}", name, available, dims[0],
                                   dims[1], dims[2], type_s, bytes));
  // Compressed data can expand ~1000x at most with deflate; refuse absurd promises before allocating.
  if (enc != "raw" && bytes > available * 1100 + (1u << 20))
    return input_error(fmt::format("{}: the header promises {} bytes from {} compressed bytes; the file is corrupt", name,
                                   bytes, available));
  const bool swap = (big_endian != (std::endian::native == std::endian::big)) && ti.bytes > 1;
  const detail::Sample sample = ti.is_float ? (ti.bytes == 4 ? detail::Sample::F32 : detail::Sample::F64)
                                : ti.bytes == 1 ? (ti.is_signed ? detail::Sample::I8 : detail::Sample::U8)
                                : ti.bytes == 2 ? (ti.is_signed ? detail::Sample::I16 : detail::Sample::U16)
                                                : (ti.is_signed ? detail::Sample::I32 : detail::Sample::U32);
  v.type = detail::voxel_type_for(sample, {});
  if (enc == "raw" && map_above > 0 && bytes > map_above && detail::usable_in_place(sample, swap, {}, data_offset)) {
    // The voxels as they lie in the file: mapped, no copy (their pages are read as they are used).
    d.close();
    IFO_TRY(mapping, MappedFile::open(data_path));
    v.mapped = mapping;
    v.mapped_offset = size_t(data_offset);
    note_mapped(data_path, bytes, notes, progress);
    return v;
  }
  if (cache && map_above > 0 && bytes > map_above) {
    // Too large to hold and not usable as it lies (gzip, the other byte order, a converted type):
    // decoded a slice at a time from the mapped data file into the cache, which is then mapped.
    d.close();
    IFO_TRY(mapping, MappedFile::open(data_path));
    std::shared_ptr<detail::ByteStream> stream;
    if (enc == "raw") {
      stream = detail::mapped_stream(mapping, data_offset, name);
    } else {
      IFO_TRY(z, detail::inflate_stream(mapping, data_offset, name));
      stream = std::move(z);
    }
    if (progress) progress->total += available;
    const uint64_t slice = uint64_t(dims[0]) * uint64_t(dims[1]);
    auto stored = std::make_shared<std::vector<std::byte>>(slice * uint64_t(ti.bytes));
    const SliceDecoder decode = [=, out_type = v.type](int64_t, std::byte* out) -> Status {
      IFO_TRY_STATUS(stream->read(stored->data(), stored->size()));
      detail::decode_samples_to(out, out_type, stored->data(), slice, sample, swap, {});
      if (progress) progress->done += available / uint64_t(dims[2]);
      return Ok{};
    };
    return (*cache)(std::move(v), decode, data_path);
  }
  ByteBuffer stored(enc == "raw" ? bytes : available);
  d.seekg(std::streamoff(data_offset));
  if (progress) progress->total += stored.size();
  if (read_counted(d, stored.data(), stored.size(), progress) != stored.size())
    return input_error(fmt::format("{}: read failed (truncated?)", name));
  if (enc == "raw")
    raw = std::move(stored);
  else {
    auto un = gunzip(stored, bytes, name);
    if (!un) return un.error();
    raw = std::move(un).value();
  }
  if (swap)
    for (uint64_t i = 0; i < count; ++i) std::reverse(raw.begin() + i * ti.bytes, raw.begin() + (i + 1) * ti.bytes);

  if (detail::lies_as_kept(sample, false, {})) {
    v.data = std::move(raw);  // (as stored, swapped above: no conversion pass)
  } else {
    v.data.resize(count * 4);
    detail::decode_samples(v, 0, raw.data(), count, sample, false, {});
  }
  return v;
}

Status write_nrrd(const fs::path& file, const scene::Volume& v, bool gzip) {
  IFO_TRY(f, AtomicFile::create(file));
  const char* type = v.type == scene::VoxelType::U8 ? "uchar" : v.type == scene::VoxelType::U16 ? "ushort" : "float";
  std::string header = fmt::format("NRRD0004\n# written by interfero\ntype: {}\ndimension: 3\nsizes: {} {} {}\n", type,
                                   v.dims[0], v.dims[1], v.dims[2]) +
                       fmt::format("spacings: {} {} {}\n", v.spacing[0], v.spacing[1], v.spacing[2]);
  if (v.unit != "voxel" && v.unit != "unit")
    header += fmt::format("space units: \"{}\" \"{}\" \"{}\"\n", v.unit, v.unit, v.unit);
  header += fmt::format("endian: {}\nencoding: {}\n", std::endian::native == std::endian::little ? "little" : "big",
                        gzip ? "gzip" : "raw");
  // A comment pads the header so the data starts at a multiple of 8 bytes: a large file is then
  // mapped with its voxels aligned (read_nrrd maps only aligned voxels).
  const size_t end = header.size() + 3;  // "#" + "\n" + the blank line's "\n"
  header += "#" + std::string((8 - end % 8) % 8, ' ') + "\n\n";
  IFO_TRY_STATUS(f.write(header));
  if (!gzip) {
    IFO_TRY_STATUS(f.write(v.voxels()));
  } else {
    uLongf cap = compressBound(uLong(v.voxels().size()));
    std::vector<Bytef> out(cap);
    z_stream zs{};
    deflateInit2(&zs, 6, Z_DEFLATED, 15 + 16, 8, Z_DEFAULT_STRATEGY);
    zs.next_in = reinterpret_cast<Bytef*>(const_cast<std::byte*>(v.voxels().data()));
    zs.avail_in = uInt(v.voxels().size());
    zs.next_out = out.data();
    zs.avail_out = uInt(out.size());
    deflate(&zs, Z_FINISH);
    deflateEnd(&zs);
    IFO_TRY_STATUS(f.write(std::as_bytes(std::span(out.data(), size_t(zs.total_out)))));
  }
  return f.commit();
}

Reader nrrd_reader() {
  // (a gzip-compressed header is not NRRD: the format compresses its data, not itself)
  return {"NRRD", "NRRD", 0,
          [](const Source& s) {
            const auto h = s.head();
            return !s.gzip() && h.size() >= 4 && std::memcmp(h.data(), "NRRD", 4) == 0 ? Match::strong : Match::none;
          },
          [](Source& s) { return read_nrrd(s.path(), s.progress(), &s.info().notes, s.options().map_above, &s.cache()); }};
}

}  // namespace interfero::io
