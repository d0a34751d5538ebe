#include <interfero/io/metaimage.hpp>
#include "builtin_readers.hpp"

#include <interfero/io/volume_io.hpp>

#include "samples.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <bit>
#include <cctype>
#include <cmath>
#include <cstring>
#include <map>
#include <sstream>

namespace interfero::io {

namespace {

// A header is text; no real one is near this long, and a binary file must not be scanned to its end.
constexpr size_t kMaxHeader = 1 << 16;
constexpr int64_t kMaxDim = 1000000;

std::string trim(std::string s) {
  const auto b = s.find_first_not_of(" \t\r");
  const auto e = s.find_last_not_of(" \t\r");
  return b == std::string::npos ? "" : s.substr(b, e - b + 1);
}

std::string lower(std::string s) {
  for (auto& c : s) c = char(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

// The keys MetaIO writes for images (any case: writers differ), and the header's last one.
const char* const kKeys[] = {"objecttype", "objectsubtype", "ndims", "dimsize", "elementtype", "elementspacing",
                             "elementsize", "elementbyteordermsb", "binarydatabyteordermsb", "binarydata", "headersize",
                             "compresseddata", "compresseddatasize", "elementnumberofchannels", "offset", "position",
                             "origin", "transformmatrix", "rotation", "orientation", "anatomicalorientation",
                             "centerofrotation", "elementmin", "elementmax", "comment", "name", "id", "parentid",
                             "color", "modality", "elementdatafile", "sequenceid", "acquisitiondate"};

bool known_key(const std::string& k) { return std::find(std::begin(kKeys), std::end(kKeys), k) != std::end(kKeys); }

struct Line {
  std::string key, value;  // key lower-cased
};

// The header's lines up to and including ElementDataFile; `end` is the byte after that line.
// Returns false when the bytes are not a MetaImage header at all.
bool header_lines(std::span<const std::byte> b, std::vector<Line>& lines, size_t& end) {
  size_t pos = 0;
  const size_t limit = std::min(b.size(), kMaxHeader);
  while (pos < limit) {
    size_t eol = pos;
    while (eol < limit && std::to_integer<char>(b[eol]) != '\n') ++eol;
    if (eol == limit && limit < b.size()) return false;  // a line longer than any header's
    std::string line(reinterpret_cast<const char*>(b.data() + pos), eol - pos);
    const size_t next = eol < b.size() ? eol + 1 : eol;
    for (char c : line)
      if (c == '\0') return false;
    const std::string t = trim(line);
    if (!t.empty()) {
      const auto eq = t.find('=');
      if (eq == std::string::npos) return false;
      Line l{lower(trim(t.substr(0, eq))), trim(t.substr(eq + 1))};
      if (l.key.empty()) return false;
      lines.push_back(l);
      if (l.key == "elementdatafile") {
        end = next;
        return true;
      }
    }
    pos = next;
  }
  return false;
}

std::vector<std::string> words(const std::string& s) {
  std::istringstream in(s);
  std::vector<std::string> w;
  for (std::string x; in >> x;) w.push_back(x);
  return w;
}

bool parse_double(const std::string& s, double& out) {
  char* stop = nullptr;
  out = std::strtod(s.c_str(), &stop);
  return !s.empty() && *stop == '\0' && std::isfinite(out);
}

bool parse_int(const std::string& s, int64_t& out) {
  if (s.empty() || s.size() > 18) return false;
  char* stop = nullptr;
  out = std::strtoll(s.c_str(), &stop, 10);
  return *stop == '\0';
}

bool parse_bool(const std::string& s, bool& out) {
  const std::string l = lower(s);
  if (l == "true" || l == "1") return out = true, true;
  if (l == "false" || l == "0") return out = false, true;
  return false;
}

const std::map<std::string, detail::Sample>& element_types() {
  static const std::map<std::string, detail::Sample> t = {
      {"MET_CHAR", detail::Sample::I8},      {"MET_UCHAR", detail::Sample::U8},       {"MET_SHORT", detail::Sample::I16},
      {"MET_USHORT", detail::Sample::U16},   {"MET_INT", detail::Sample::I32},        {"MET_UINT", detail::Sample::U32},
      {"MET_LONG", detail::Sample::I32},     {"MET_ULONG", detail::Sample::U32},      {"MET_LONG_LONG", detail::Sample::I64},
      {"MET_ULONG_LONG", detail::Sample::U64}, {"MET_FLOAT", detail::Sample::F32},    {"MET_DOUBLE", detail::Sample::F64}};
  return t;
}

ByteBuffer join(const std::vector<ByteBuffer>& parts) {
  size_t n = 0;
  for (const auto& p : parts) n += p.size();
  ByteBuffer out(n);
  size_t at = 0;
  for (const auto& p : parts) {
    std::memcpy(out.data() + at, p.data(), p.size());
    at += p.size();
  }
  return out;
}

}  // namespace

bool looks_like_metaimage(std::span<const std::byte> bytes) {
  std::vector<Line> lines;
  size_t end = 0;
  if (!header_lines(bytes, lines, end)) return false;
  return known_key(lines.front().key) &&
         std::any_of(lines.begin(), lines.end(), [](const Line& l) { return l.key == "ndims" || l.key == "dimsize"; });
}

Result<scene::Volume> read_metaimage(std::span<const std::byte> file, const std::string& name, const MetaFileReader& read,
                                     int channel, MetaImageInfo* info_out) {
  MetaImageInfo info;
  std::vector<Line> lines;
  size_t header_end = 0;
  if (!header_lines(file, lines, header_end))
    return input_error(fmt::format("{}: not a MetaImage header (Key = Value lines ending with ElementDataFile)", name));
  std::map<std::string, std::string> kv;
  for (const auto& l : lines) kv[l.key] = l.value;
  auto bad = [&](const std::string& key, const std::string& why) {
    return input_error(fmt::format("{}: {} = {}: {}", name, key, kv.count(lower(key)) ? kv[lower(key)] : "", why));
  };
  auto get = [&](const char* key) -> const std::string* {
    auto it = kv.find(key);
    return it == kv.end() ? nullptr : &it->second;
  };
  if (const auto* ot = get("objecttype"); ot && lower(*ot) != "image")
    return bad("ObjectType", "not an image (Interfero reads MetaImage images)");
  const std::string* nd = get("ndims");
  int64_t ndims = 0;
  if (!nd || !parse_int(*nd, ndims)) return input_error(fmt::format("{}: NDims is missing or not a number", name));
  if (ndims < 2 || ndims > 3)
    return bad("NDims", ndims > 3 ? "a series of volumes (4-D and more) is not read; extract one 3-D volume"
                                  : "Interfero reads 2-D images and 3-D volumes");
  info.ndims = int(ndims);
  auto numbers = [&](const char* key, size_t n, std::vector<double>& out) -> Status {
    const std::string* v = get(key);
    out.clear();
    if (!v) return Ok{};
    for (const auto& w : words(*v)) {
      double d;
      if (!parse_double(w, d)) return bad(key, "not a list of numbers");
      out.push_back(d);
    }
    if (out.size() != n) return bad(key, fmt::format("expected {} numbers", n));
    return Ok{};
  };
  std::vector<double> dims_d;
  IFO_TRY_STATUS(numbers("dimsize", size_t(ndims), dims_d));
  if (dims_d.empty()) return input_error(fmt::format("{}: DimSize is missing", name));
  scene::Volume v;
  v.dims = {1, 1, 1};
  for (int a = 0; a < ndims; ++a) {
    if (!(dims_d[size_t(a)] >= 1 && dims_d[size_t(a)] <= double(kMaxDim)) || dims_d[size_t(a)] != std::floor(dims_d[size_t(a)]))
      return bad("DimSize", fmt::format("each size must be a whole number from 1 to {}", kMaxDim));
    v.dims[size_t(a)] = int64_t(dims_d[size_t(a)]);
  }
  // Spacing: ElementSpacing, else ElementSize, else one unit.
  std::vector<double> sp;
  IFO_TRY_STATUS(numbers("elementspacing", size_t(ndims), sp));
  if (sp.empty()) IFO_TRY_STATUS(numbers("elementsize", size_t(ndims), sp));
  for (size_t a = 0; a < sp.size(); ++a) {
    if (!(sp[a] > 0)) return bad(get("elementspacing") ? "ElementSpacing" : "ElementSize", "spacings must be positive");
    v.spacing[a] = sp[a];
  }
  v.unit = "mm";
  info.notes.push_back("MetaImage has no length unit: read as mm, as ITK and 3D Slicer read it");
  if (ndims == 2) {
    v.spacing[2] = v.spacing[0];  // one voxel thick, as thick as a pixel is wide
    info.notes.push_back(fmt::format("a 2-D image, read as a one-slice volume ({}x{}x1, z spacing = x spacing)", v.dims[0],
                                     v.dims[1]));
  }
  // Element type and channels.
  const std::string* et = get("elementtype");
  if (!et) return input_error(fmt::format("{}: ElementType is missing", name));
  std::string type_name = *et;
  if (type_name.size() > 6 && type_name.substr(type_name.size() - 6) == "_ARRAY") type_name.resize(type_name.size() - 6);
  const auto t = element_types().find(type_name);
  if (t == element_types().end())
    return bad("ElementType", "not one of MET_CHAR, MET_UCHAR, MET_SHORT, MET_USHORT, MET_INT, MET_UINT, MET_LONG, "
                              "MET_ULONG, MET_LONG_LONG, MET_ULONG_LONG, MET_FLOAT, MET_DOUBLE");
  const detail::Sample sample = t->second;
  int64_t channels = 1;
  if (const auto* c = get("elementnumberofchannels"); c && (!parse_int(*c, channels) || channels < 1 || channels > 64))
    return bad("ElementNumberOfChannels", "must be a whole number from 1 to 64");
  info.channels = int(channels);
  if (channels > 1 && channel < 0)
    return input_error(fmt::format("{}: {} channels per voxel; pick one with --channel 0..{} (R, G, B name the first "
                                   "three)",
                                   name, channels, channels - 1));
  if (channel >= channels)
    return input_error(fmt::format("{}: --channel {} asked for, the image has {} channel{}", name, channel, channels,
                                   channels == 1 ? "" : "s"));
  if (channels > 1) info.notes.push_back(fmt::format("channel {} of {} read", channel, channels));
  bool msb = false, binary = true, compressed = false;
  for (const char* k : {"elementbyteordermsb", "binarydatabyteordermsb"})
    if (const auto* s = get(k); s && !parse_bool(*s, msb)) return bad(k, "must be True or False");
  if (const auto* s = get("binarydata"); s && !parse_bool(*s, binary)) return bad("BinaryData", "must be True or False");
  if (!binary) return bad("BinaryData", "ASCII data is not read (write it as binary)");
  if (const auto* s = get("compresseddata"); s && !parse_bool(*s, compressed))
    return bad("CompressedData", "must be True or False");
  info.compressed = compressed;
  int64_t header_size = 0;
  if (const auto* s = get("headersize"); s && (!parse_int(*s, header_size) || header_size < -1))
    return bad("HeaderSize", "must be a byte count, or -1 (the data is the file's last bytes)");
  int64_t compressed_size = -1;
  if (const auto* s = get("compresseddatasize"); s && (!parse_int(*s, compressed_size) || compressed_size < 0))
    return bad("CompressedDataSize", "must be a byte count");
  // Where the volume sits in the world: read and reported (spacing is what rendering uses).
  std::vector<double> off, mat;
  for (const char* k : {"offset", "position", "origin"}) {
    if (!off.empty()) break;
    IFO_TRY_STATUS(numbers(k, size_t(ndims), off));
  }
  for (size_t a = 0; a < off.size(); ++a) info.offset[a] = off[a];
  for (int a = 0; a < 3; ++a) v.origin[size_t(a)] = info.offset[size_t(a)];
  for (const char* k : {"transformmatrix", "rotation", "orientation"}) {
    if (!mat.empty()) break;
    IFO_TRY_STATUS(numbers(k, size_t(ndims * ndims), mat));
  }
  bool identity = true;
  for (int r = 0; r < ndims && !mat.empty(); ++r)
    for (int c = 0; c < ndims; ++c) {
      const double m = mat[size_t(r * ndims + c)];
      info.matrix[size_t(r * 3 + c)] = m;
      identity = identity && std::abs(m - (r == c ? 1.0 : 0.0)) < 1e-9;
    }
  if (!identity) {
    const std::string text = fmt::format("TransformMatrix = {} is not the identity: the volume is rendered in its own "
                                         "voxel axes (spacing only), not rotated into the world",
                                         kv["transformmatrix"].empty() ? (kv["rotation"].empty() ? kv["orientation"] : kv["rotation"])
                                                                       : kv["transformmatrix"]);
    spdlog::warn("{}: {}", name, text);
    info.notes.push_back(text);
  }
  if (const auto* s = get("anatomicalorientation")) info.orientation = *s;

  // The data.
  const int bytes = detail::sample_bytes(sample);
  const uint64_t voxels = v.voxel_count();
  const uint64_t need = voxels * uint64_t(channels) * uint64_t(bytes);
  if (need > (uint64_t(1) << 40)) return input_error(fmt::format("{}: {} bytes of data is beyond what Interfero reads", name, need));
  const std::string target = kv["elementdatafile"];
  // The data of one file (the whole image, or one slice of a list): after its HeaderSize, or its
  // last bytes with HeaderSize -1, inflated when compressed.
  auto payload = [&](std::span<const std::byte> data, uint64_t want, const std::string& what) -> Result<ByteBuffer> {
    if (compressed) {
      std::span<const std::byte> z = data;
      if (header_size > 0) {
        if (uint64_t(header_size) > z.size()) return input_error(fmt::format("{}: HeaderSize is beyond {}", name, what));
        z = z.subspan(size_t(header_size));
      }
      if (compressed_size >= 0) {
        if (uint64_t(compressed_size) > z.size())
          return input_error(fmt::format("{}: CompressedDataSize {} is beyond the {} bytes of {}", name, compressed_size,
                                         z.size(), what));
        z = header_size == -1 ? z.subspan(z.size() - size_t(compressed_size)) : z.first(size_t(compressed_size));
      }
      IFO_TRY(plain, gunzip_bounded(z, want + 1, what));
      if (plain.size() != want)
        return input_error(fmt::format("{}: {} inflates to {} bytes, {} needs {}", name, what, plain.size(), kv["dimsize"], want));
      return plain;
    }
    const uint64_t skip = header_size > 0 ? uint64_t(header_size) : 0;
    if (skip > data.size()) return input_error(fmt::format("{}: HeaderSize is beyond {}", name, what));
    if (data.size() - skip < want)
      return input_error(fmt::format("{}: {} holds {} bytes of data, DimSize {} of {} needs {}", name, what,
                                     data.size() - skip, kv["dimsize"], *et, want));
    const size_t start = header_size == -1 ? data.size() - size_t(want) : size_t(skip);
    ByteBuffer out(static_cast<size_t>(want));
    std::memcpy(out.data(), data.data() + start, size_t(want));
    return out;
  };
  ByteBuffer raw;
  const auto tw = words(target);
  if (lower(target) == "local") {
    info.data_file = "LOCAL";
    // HeaderSize counts from the file's start in MetaIO (and -1 from its end); with LOCAL data the
    // header itself is the usual prefix, so 0 means "right after the header".
    IFO_TRY(p, payload(header_size == 0 ? file.subspan(header_end) : file, need, "the file"));
    raw = std::move(p);
  } else if (!tw.empty() && lower(tw[0]) == "list") {
    // Slice files, one a line after the header (or on the same line after LIST).
    if (compressed) return bad("ElementDataFile", "a LIST of compressed files is not read");
    std::vector<std::string> names(tw.begin() + 1, tw.end());
    if (!names.empty() && (lower(names[0]) == "2d" || lower(names[0]) == "3d")) names.erase(names.begin());
    size_t pos = header_end;
    const uint64_t slices = uint64_t(v.dims[size_t(ndims - 1)]);
    while (names.size() < slices && pos < file.size()) {
      size_t eol = pos;
      while (eol < file.size() && std::to_integer<char>(file[eol]) != '\n') ++eol;
      const std::string l = trim(std::string(reinterpret_cast<const char*>(file.data() + pos), eol - pos));
      if (!l.empty()) names.push_back(l);
      pos = eol + 1;
    }
    if (names.size() != slices)
      return bad("ElementDataFile", fmt::format("a LIST of {} files for {} slices", names.size(), slices));
    info.data_file = fmt::format("LIST ({} files)", names.size());
    // Each slice is checked against its file before anything of DimSize's size is allocated.
    const uint64_t per = need / slices;
    std::vector<ByteBuffer> parts;
    for (size_t k = 0; k < names.size(); ++k) {
      IFO_TRY(bytes_k, read(names[k]));
      IFO_TRY(p, payload(bytes_k, per, names[k]));
      parts.push_back(std::move(p));
    }
    raw = join(parts);
  } else if (tw.size() >= 3 && target.find('%') != std::string::npos) {
    // A printf pattern: "slice%03d.raw START STOP [STEP]".
    if (compressed) return bad("ElementDataFile", "a pattern of compressed files is not read");
    int64_t first = 0, last = 0, step = 1;
    if (!parse_int(tw[1], first) || !parse_int(tw[2], last) || (tw.size() >= 4 && !parse_int(tw[3], step)) || step == 0 ||
        tw.size() > 4)
      return bad("ElementDataFile", "a pattern needs FORMAT START STOP [STEP] with whole numbers");
    const std::string& pattern = tw[0];
    // Exactly one integer conversion, nothing else that printf would read.
    const auto pc = pattern.find('%');
    size_t q = pc + 1;
    while (q < pattern.size() && (std::isdigit(static_cast<unsigned char>(pattern[q])) || pattern[q] == '0')) ++q;
    if (q >= pattern.size() || (pattern[q] != 'd' && pattern[q] != 'i') || pattern.find('%', q) != std::string::npos)
      return bad("ElementDataFile", "the pattern must hold one %d (with an optional width, e.g. %03d)");
    const int64_t count = (last - first) / step + 1;
    const uint64_t slices = uint64_t(v.dims[size_t(ndims - 1)]);
    if (count < 1 || uint64_t(count) != slices)
      return bad("ElementDataFile", fmt::format("the pattern names {} files for {} slices", std::max<int64_t>(count, 0), slices));
    info.data_file = fmt::format("{} ({} files)", target, count);
    const uint64_t per = need / slices;
    std::vector<ByteBuffer> parts;
    for (int64_t k = 0; k < count; ++k) {
      char buf[4096];
      std::snprintf(buf, sizeof buf, pattern.c_str(), int(first + k * step));
      IFO_TRY(bytes_k, read(buf));
      IFO_TRY(p, payload(bytes_k, per, buf));
      parts.push_back(std::move(p));
    }
    raw = join(parts);
  } else {
    if (target.empty()) return bad("ElementDataFile", "names no data");
    info.data_file = target;
    IFO_TRY(bytes_f, read(target));
    IFO_TRY(p, payload(bytes_f, need, target));
    raw = std::move(p);
  }

  // Decode (one channel of interleaved ones).
  const bool swap = msb != (std::endian::native == std::endian::big);
  v.type = detail::voxel_type_for(sample, {});
  v.data.resize(size_t(voxels * scene::voxel_type_size(v.type)));
  if (channels == 1) {
    detail::decode_samples(v, 0, raw.data(), voxels, sample, swap, {});
  } else {
    ByteBuffer one(static_cast<size_t>(voxels * uint64_t(bytes)));
    for (uint64_t i = 0; i < voxels; ++i)
      std::memcpy(one.data() + i * uint64_t(bytes), raw.data() + (i * uint64_t(channels) + uint64_t(channel)) * uint64_t(bytes),
                  size_t(bytes));
    detail::decode_samples(v, 0, one.data(), voxels, sample, swap, {});
  }
  if (info_out) *info_out = std::move(info);
  return v;
}

Reader metaimage_reader() {
  return {"MetaImage", "MetaImage", kChannel,
          [](const Source& s) { return looks_like_metaimage(s.head()) ? Match::strong : Match::none; },
          [](Source& s) -> Result<scene::Volume> {
            namespace fs = std::filesystem;
            IFO_TRY(bytes, s.content());
            // Data files beside the header, by name relative to its folder; never the header itself.
            const MetaFileReader read_beside = [&s](const std::string& data_name) -> Result<ByteBuffer> {
              const fs::path p = s.path().parent_path() / data_name;
              std::error_code ec;
              if (!fs::exists(p, ec))
                return input_error(fmt::format("{}: its data file {} does not exist", s.name(), p.string()));
              if (fs::equivalent(p, s.path(), ec)) return input_error(fmt::format("{}: names itself as its data file", s.name()));
              return s.read_file(p);
            };
            MetaImageInfo mi;
            IFO_TRY(v, read_metaimage(bytes, s.name(), read_beside, s.options().channel, &mi));
            s.info().notes = mi.notes;
            s.info().metaimage = std::move(mi);
            return v;
          }};
}

}  // namespace interfero::io
