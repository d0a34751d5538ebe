#include <interfero/io/volume_io.hpp>

#include <interfero/io/nrrd.hpp>
#include <interfero/io/raw_sidecar.hpp>

#include <zlib.h>

#include <fstream>

namespace interfero::io {

namespace fs = std::filesystem;

Result<std::vector<std::byte>> gunzip_bounded(std::span<const std::byte> in, uint64_t limit, const std::string& name) {
  std::vector<std::byte> out;
  z_stream zs{};
  if (inflateInit2(&zs, 15 + 32) != Z_OK) return internal_error("zlib init failed");
  zs.next_in = reinterpret_cast<Bytef*>(const_cast<std::byte*>(in.data()));
  zs.avail_in = uInt(std::min<size_t>(in.size(), UINT32_MAX));
  int rc = Z_OK;
  while (rc != Z_STREAM_END) {
    if (out.size() >= limit) {
      inflateEnd(&zs);
      return input_error(fmt::format("{}: the gzip data expands beyond {} bytes; the file is corrupt", name, limit));
    }
    const size_t chunk = size_t(std::min<uint64_t>(limit - out.size(), 1u << 24));
    const size_t before = out.size();
    out.resize(before + chunk);
    zs.next_out = reinterpret_cast<Bytef*>(out.data() + before);
    zs.avail_out = uInt(chunk);
    rc = inflate(&zs, Z_NO_FLUSH);
    out.resize(before + (chunk - zs.avail_out));
    if (rc == Z_BUF_ERROR && zs.avail_in == 0) break;  // truncated stream
    if (rc != Z_OK && rc != Z_STREAM_END) {
      inflateEnd(&zs);
      return input_error(fmt::format("{}: the gzip data is corrupt ({})", name, zs.msg ? zs.msg : "inflate failed"));
    }
  }
  inflateEnd(&zs);
  if (rc != Z_STREAM_END) return input_error(fmt::format("{}: the gzip data is truncated", name));
  return out;
}

namespace {
Result<std::vector<std::byte>> read_all(const fs::path& file) {
  std::ifstream f(file, std::ios::binary);
  if (!f) return input_error(fmt::format("{}: cannot be opened (permission?)", file.string()));
  f.seekg(0, std::ios::end);
  const auto size = f.tellg();
  if (size < 0) return input_error(fmt::format("{}: cannot be read", file.string()));
  std::vector<std::byte> bytes(static_cast<size_t>(size));
  f.seekg(0);
  f.read(reinterpret_cast<char*>(bytes.data()), size);
  if (f.gcount() != size) return input_error(fmt::format("{}: read failed", file.string()));
  return bytes;
}
std::string as_text(const std::vector<std::byte>& b) { return std::string(reinterpret_cast<const char*>(b.data()), b.size()); }
}  // namespace

Result<scene::Volume> open_volume(const fs::path& file, VolumeFileInfo* info) {
  const std::string name = file.string();
  std::error_code ec;
  if (!fs::exists(file, ec)) return input_error(fmt::format("{}: no such file", name));
  if (fs::is_directory(file, ec)) return input_error(fmt::format("{}: is a directory, not a volume file", name));
  std::ifstream probe(file, std::ios::binary);
  if (!probe) return input_error(fmt::format("{}: cannot be opened (permission?)", name));
  char magic[4] = {};
  probe.read(magic, sizeof magic);
  if (probe.gcount() == 0) return input_error(fmt::format("{}: the file is empty", name));
  VolumeFileInfo local;
  VolumeFileInfo& fi = info ? *info : local;
  if (std::string(magic, 4) == "NRRD") {
    fi.format = "NRRD";
    return read_nrrd(file);
  }
  IFO_TRY(bytes, read_all(file));
  if (bytes.size() >= 2 && std::to_integer<uint8_t>(bytes[0]) == 0x1f && std::to_integer<uint8_t>(bytes[1]) == 0x8b) {
    // Deflate expands at most ~1032:1.
    IFO_TRY(plain, gunzip_bounded(bytes, uint64_t(bytes.size()) * 1100 + (1u << 20), name));
    bytes = std::move(plain);
    fi.gzip = true;
  }
  if (looks_like_mrc(bytes)) {
    fi.format = "MRC";
    MrcInfo mi;
    auto v = read_mrc(bytes, name, &mi);
    if (v) fi.header_stats = mi.stats;
    return v;
  }
  if (!bytes.empty() && std::to_integer<char>(bytes[0]) == '{') {
    // A sidecar opened directly.
    const std::string text = as_text(bytes);
    IFO_TRY(data_file, sidecar_data_file(text, file));
    if (data_file.empty()) return input_error(fmt::format("{}: a JSON sidecar needs \"raw\": the data file's name", name));
    if (fs::equivalent(data_file, file, ec)) return input_error(fmt::format("{}: the sidecar names itself as data", name));
    if (!fs::exists(data_file, ec))
      return input_error(fmt::format("{}: its data file {} does not exist", name, data_file.string()));
    IFO_TRY(data, read_all(data_file));
    fi.format = "raw";
    return read_raw(text, data, name);
  }
  const fs::path sidecar = file.string() + ".json";
  if (fs::exists(sidecar, ec)) {
    IFO_TRY(side, read_all(sidecar));
    fi.format = "raw";
    return read_raw(as_text(side), bytes, name);
  }
  return input_error(fmt::format("{}: not a volume format Interfero reads (NRRD, MRC/CCP4, raw with a JSON sidecar "
                                 "named {}.json)",
                                 name, file.filename().string()));
}

}  // namespace interfero::io
