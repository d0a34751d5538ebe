#include <interfero/io/volume_io.hpp>

#include <interfero/io/decode_cache.hpp>
#include <interfero/io/dicom.hpp>
#include <interfero/io/metaimage.hpp>
#include <interfero/io/nifti.hpp>
#include <interfero/io/nrrd.hpp>
#include <interfero/io/raw_sidecar.hpp>
#include <interfero/io/tiff.hpp>
#include <interfero/io/zarr.hpp>

#include "byte_stream.hpp"
#include "mapped_note.hpp"

#include <unistd.h>

#include <zlib.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <thread>
#include <cctype>
#include <cstring>
#include <fstream>

namespace interfero::io {

namespace fs = std::filesystem;

Result<ByteBuffer> gunzip_bounded(std::span<const std::byte> in, uint64_t limit, const std::string& name) {
  return inflate_bounded(in, limit, name, false);
}

Result<ByteBuffer> inflate_bounded(std::span<const std::byte> in, uint64_t limit, const std::string& name, bool raw) {
  const char* what = raw ? "deflated data" : "gzip data";
  ByteBuffer out;
  z_stream zs{};
  // Raw deflate has no header; otherwise zlib or gzip, detected from the header.
  if (inflateInit2(&zs, raw ? -15 : 15 + 32) != Z_OK) return internal_error("zlib init failed");
  zs.next_in = reinterpret_cast<Bytef*>(const_cast<std::byte*>(in.data()));
  zs.avail_in = uInt(std::min<size_t>(in.size(), UINT32_MAX));
  int rc = Z_OK;
  while (rc != Z_STREAM_END) {
    if (out.size() >= limit) {
      inflateEnd(&zs);
      return input_error(fmt::format("{}: the {} expands beyond {} bytes; the file is corrupt", name, what, limit));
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
      return input_error(fmt::format("{}: the {} is corrupt ({})", name, what, zs.msg ? zs.msg : "inflate failed"));
    }
  }
  inflateEnd(&zs);
  if (rc != Z_STREAM_END) return input_error(fmt::format("{}: the {} is truncated", name, what));
  return out;
}

uint64_t read_counted(std::istream& in, std::byte* dst, uint64_t n, ReadProgress* progress) {
  constexpr uint64_t kPiece = uint64_t(16) << 20;
  // (tests of a cancelled load: a read slow enough to be cancelled in its middle)
  static const int delay_ms = [] {
    const char* e = std::getenv("INTERFERO_TEST_READ_PIECE_DELAY_MS");
    return e ? std::clamp(std::atoi(e), 0, 10000) : 0;
  }();
  uint64_t got = 0;
  while (got < n) {
    if (progress && progress->cancelled) break;
    if (delay_ms > 0) std::this_thread::sleep_for(std::chrono::milliseconds(delay_ms));
    const uint64_t want = std::min(kPiece, n - got);
    in.read(reinterpret_cast<char*>(dst + got), std::streamsize(want));
    const uint64_t r = uint64_t(in.gcount());
    got += r;
    if (progress) progress->done += r;
    if (r < want) break;
  }
  return got;
}

namespace {
// `counted`: the caller already added the file's size to the progress total (a folder sums its files first).
Result<ByteBuffer> read_all(const fs::path& file, ReadProgress* progress, bool counted = false) {
  std::ifstream f(file, std::ios::binary);
  if (!f) return input_error(fmt::format("{}: cannot be opened (permission?)", file.string()));
  f.seekg(0, std::ios::end);
  const auto size = f.tellg();
  if (size < 0) return input_error(fmt::format("{}: cannot be read", file.string()));
  ByteBuffer bytes(static_cast<size_t>(size));
  f.seekg(0);
  if (progress && !counted) progress->total += uint64_t(size);
  const uint64_t got = read_counted(f, bytes.data(), uint64_t(size), progress);
  if (progress && progress->cancelled) return input_error(fmt::format("{}: the read was cancelled", file.string()));
  if (got != uint64_t(size))
    return input_error(fmt::format("{}: read failed", file.string()));
  return bytes;
}
std::string as_text(const ByteBuffer& b) { return std::string(reinterpret_cast<const char*>(b.data()), b.size()); }

bool is_gzip(std::span<const std::byte> b) {
  return b.size() >= 2 && std::to_integer<uint8_t>(b[0]) == 0x1f && std::to_integer<uint8_t>(b[1]) == 0x8b;
}


// The decode cache bound for a reader: a decode of `source` is keyed by it and by `header`, the file
// opened (a detached header, a sidecar; the same file for most formats), so that an edit of either
// is a new decode, and by the read options that change the voxels.
DecodeCache decode_cache_for(const fs::path& header, const fs::path& cache_dir, const VolumeReadOptions& options,
                             VolumeFileInfo& fi) {
  return [header, cache_dir, channel = options.channel, &fi](scene::Volume geometry, const SliceDecoder& decode,
                                                              const fs::path& source) {
    std::error_code ec;
    CacheKey key{{source}, fmt::format("channel {}", channel)};
    if (!fs::equivalent(source, header, ec)) key.files.push_back(header);
    return decode_through_cache(key, std::move(geometry), decode, cache_dir, &fi.notes);
  };
}

// A raw data file: mapped when larger than options.map_above (the volume then refers to the mapping
// where its voxels can be used as they lie: read_raw), else read.
Result<scene::Volume> read_raw_file(const std::string& sidecar, const fs::path& sidecar_file, const fs::path& data_file,
                                    const std::string& name, ReadProgress* progress, const VolumeReadOptions& options,
                                    VolumeFileInfo& fi, const fs::path& cache_dir) {
  std::error_code ec;
  const uint64_t size = fs::file_size(data_file, ec);
  if (!ec && options.map_above > 0 && size > options.map_above) {
    IFO_TRY(mapping, MappedFile::open(data_file));
    // (not usable as it lies: decoded through the cache, keyed by the data and its sidecar)
    const DecodeCache cache = decode_cache_for(sidecar_file, cache_dir, options, fi);
    IFO_TRY(v, read_raw(sidecar, mapping, name, &cache));
    note_mapped(data_file, size, v.mapped == mapping ? &fi.notes : nullptr, progress);
    return v;
  }
  IFO_TRY(data, read_all(data_file, progress));
  return read_raw(sidecar, data, name);
}

// Natural order: "slice2" before "slice10".
bool natural_less(const std::string& a, const std::string& b) {
  size_t i = 0, j = 0;
  while (i < a.size() && j < b.size()) {
    if (std::isdigit(static_cast<unsigned char>(a[i])) && std::isdigit(static_cast<unsigned char>(b[j]))) {
      size_t i2 = i, j2 = j;
      while (i2 < a.size() && std::isdigit(static_cast<unsigned char>(a[i2]))) ++i2;
      while (j2 < b.size() && std::isdigit(static_cast<unsigned char>(b[j2]))) ++j2;
      std::string na = a.substr(i, i2 - i), nb = b.substr(j, j2 - j);
      na.erase(0, std::min(na.find_first_not_of('0'), na.size()));
      nb.erase(0, std::min(nb.find_first_not_of('0'), nb.size()));
      if (na.size() != nb.size()) return na.size() < nb.size();
      if (na != nb) return na < nb;
      i = i2, j = j2;
    } else {
      if (a[i] != b[j]) return a[i] < b[j];
      ++i, ++j;
    }
  }
  return a.size() - i < b.size() - j;
}

// A folder: a DICOM series, or TIFF slices in natural name order. Hidden files and files of other
// kinds (a DICOMDIR, notes) are left out; mixing DICOM and TIFF is an error.
Result<scene::Volume> open_folder(const fs::path& dir, VolumeFileInfo& fi, ReadProgress* progress, const VolumeReadOptions& options) {
  const std::string name = dir.string();
  std::vector<fs::path> paths;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec))
    if (e.is_regular_file(ec) && e.path().filename().string().front() != '.') paths.push_back(e.path());
  if (ec) return input_error(fmt::format("{}: the folder cannot be listed ({})", name, ec.message()));
  std::sort(paths.begin(), paths.end(),
            [](const fs::path& a, const fs::path& b) { return natural_less(a.filename().string(), b.filename().string()); });
  std::erase_if(paths, [](const fs::path& p) { return p.filename() == "DICOMDIR"; });
  if (progress)
    for (const auto& p : paths) progress->total += uint64_t(fs::file_size(p, ec));
  std::vector<ByteBuffer> contents;
  std::vector<std::string> names;
  int dicom = 0, tiff = 0;
  for (const auto& p : paths) {
    IFO_TRY(bytes, read_all(p, progress, true));
    if (looks_like_dicom(bytes)) ++dicom;
    else if (looks_like_tiff(bytes)) ++tiff;
    else if (looks_like_dicom_without_preamble(bytes) || looks_like_dicom_dataset(bytes)) ++dicom;
    else continue;
    contents.push_back(std::move(bytes));
    names.push_back(p.string());
  }
  if (dicom && tiff) return input_error(fmt::format("{}: the folder mixes DICOM and TIFF files", name));
  if (dicom) {
    fi.format = "DICOM";
    std::vector<DicomFile> files;
    for (size_t i = 0; i < contents.size(); ++i) files.push_back({names[i], contents[i]});
    return read_dicom_series(files, name, options.channel);
  }
  if (tiff) {
    fi.format = "TIFF";
    std::vector<TiffFile> files;
    for (size_t i = 0; i < contents.size(); ++i) files.push_back({names[i], contents[i]});
    return read_tiff_stack(files, name);
  }
  return input_error(fmt::format("{}: is a directory without DICOM or TIFF slices", name));
}
}  // namespace

Result<scene::Volume> open_volume(const fs::path& file, VolumeFileInfo* info, ReadProgress* progress,
                                  const VolumeReadOptions& options) {
  const std::string name = file.string();
  std::error_code ec;
  if (!fs::exists(file, ec)) return input_error(fmt::format("{}: no such file", name));
  VolumeFileInfo local;
  VolumeFileInfo& fi = info ? *info : local;
  if (fs::is_directory(file, ec) && looks_like_zarr(file)) {
    ZarrInfo zi;
    auto v = read_zarr(file, options, &zi);
    if (v) {
      fi.format = zi.ome ? "OME-Zarr" : "Zarr";
      fi.notes = zi.notes;
    }
    return v;
  }
  if (fs::is_directory(file, ec)) return open_folder(file, fi, progress, options);
  std::ifstream probe(file, std::ios::binary);
  if (!probe) return input_error(fmt::format("{}: cannot be opened (permission?)", name));
  char magic[4] = {};
  probe.read(magic, sizeof magic);
  if (probe.gcount() == 0) return input_error(fmt::format("{}: the file is empty", name));
  // A file too large to hold that cannot be used as it lies is decoded once into the cache, then
  // mapped (io/decode_cache.hpp).
  const fs::path cache_dir = options.cache_dir.empty() ? default_cache_dir() : options.cache_dir;
  const DecodeCache cache = decode_cache_for(file, cache_dir, options, fi);
  if (std::string(magic, 4) == "NRRD") {
    fi.format = "NRRD";
    return read_nrrd(file, progress, &fi.notes, options.map_above, &cache);
  }
  // A large raw data file with its sidecar beside: mapped rather than read (read_raw_file).
  if (const fs::path beside = file.string() + ".json"; options.map_above > 0 && fs::exists(beside, ec) &&
                                                      fs::file_size(file, ec) > options.map_above) {
    IFO_TRY(side, read_all(beside, progress));
    fi.format = "raw";
    return read_raw_file(as_text(side), beside, file, name, progress, options, fi, cache_dir);
  }
  // A large MRC, NIfTI or TIFF file: mapped rather than read (the reader adopts the mapping where
  // its voxels lie as the engine keeps them, else decodes from it through the cache: no second copy
  // of the file in memory either way).
  if (const uint64_t size = fs::file_size(file, ec); !ec && options.map_above > 0 && size > options.map_above) {
    IFO_TRY(mapping, MappedFile::open(file));
    const auto bytes = mapping->bytes();
    if (looks_like_mrc(bytes)) {
      fi.format = "MRC";
      MrcInfo mi;
      // (a permuted file gathers its slices in chunks of at most a quarter of the budget, 64 MiB)
      const uint64_t gather = std::clamp<uint64_t>(options.map_above / 4, 1, uint64_t(64) << 20);
      IFO_TRY(v, read_mrc(mapping, name, &mi, &cache, gather));
      fi.header_stats = mi.stats;
      fi.notes.insert(fi.notes.end(), mi.notes.begin(), mi.notes.end());
      // (as it lies; the cache said its own note)
      note_mapped(file, size, v.mapped == mapping ? &fi.notes : nullptr, progress);
      return v;
    }
    if (looks_like_nifti(bytes) && !nifti_is_pair(bytes)) {
      fi.format = "NIfTI";
      NiftiInfo ni;
      IFO_TRY(v, read_nifti(bytes.first(std::min<size_t>(bytes.size(), 540)), name, mapping, false, cache, &ni));
      fi.nifti = ni;
      note_mapped(file, size, v.mapped == mapping ? &fi.notes : nullptr, progress);
      return v;
    }
    if (looks_like_tiff(bytes) && !looks_like_dicom(bytes)) {
      fi.format = "TIFF";
      bool in_place = false;
      IFO_TRY(v, read_tiff(mapping, name, cache, &in_place));
      note_mapped(file, size, in_place ? &fi.notes : nullptr, progress);
      return v;
    }
  }
  // A gzip-compressed NIfTI file whose voxels would take more than map_above: inflated as it is
  // decoded, a slice at a time, into the cache (its header, at the stream's start, says how large).
  if (options.map_above > 0 && is_gzip(std::as_bytes(std::span(magic, size_t(probe.gcount()))))) {
    IFO_TRY(mapping, MappedFile::open(file));
    std::vector<std::byte> head(540);
    bool readable = false;
    if (auto z = detail::inflate_stream(mapping, 0, name); z) readable = bool(z.value()->read(head.data(), head.size()));
    if (readable && looks_like_nifti(head) && !nifti_is_pair(head) && nifti_data_end(head) > options.map_above) {
      fi.format = "NIfTI";
      fi.gzip = true;
      NiftiInfo ni;
      IFO_TRY(v, read_nifti(head, name, mapping, true, cache, &ni));
      fi.nifti = ni;
      if (progress) progress->total += fs::file_size(file, ec), progress->done += fs::file_size(file, ec);
      return v;
    }
  }
  IFO_TRY(bytes, read_all(file, progress));
  if (is_gzip(bytes)) {
    // Deflate expands at most ~1032:1.
    IFO_TRY(plain, gunzip_bounded(bytes, uint64_t(bytes.size()) * 1100 + (1u << 20), name));
    bytes = std::move(plain);
    fi.gzip = true;
  }
  if (looks_like_metaimage(bytes)) {
    fi.format = "MetaImage";
    // Data files beside the header, by name relative to its folder; never the header itself.
    const MetaFileReader read_beside = [&](const std::string& data_name) -> Result<ByteBuffer> {
      const fs::path p = file.parent_path() / data_name;
      std::error_code e2;
      if (!fs::exists(p, e2)) return input_error(fmt::format("{}: its data file {} does not exist", name, p.string()));
      if (fs::equivalent(p, file, e2)) return input_error(fmt::format("{}: names itself as its data file", name));
      fi.data_files.push_back(p);
      return read_all(p, progress);
    };
    MetaImageInfo mi;
    auto v = read_metaimage(bytes, name, read_beside, options.channel, &mi);
    if (v) {
      fi.notes = mi.notes;
      fi.metaimage = std::move(mi);
    }
    return v;
  }
  if (looks_like_mrc(bytes)) {
    fi.format = "MRC";
    MrcInfo mi;
    auto v = read_mrc(bytes, name, &mi);
    if (v) fi.header_stats = mi.stats, fi.notes.insert(fi.notes.end(), mi.notes.begin(), mi.notes.end());
    return v;
  }
  if (looks_like_nifti(bytes)) {
    fi.format = "NIfTI";
    NiftiInfo ni;
    ByteBuffer image;
    // A .hdr/.img pair: the data sits beside the header (possibly gzip-compressed).
    if (nifti_is_pair(bytes)) {
      fs::path img = file;
      if (img.extension() == ".gz") img.replace_extension();
      img.replace_extension(".img");
      if (!fs::exists(img, ec) && fs::exists(img.string() + ".gz", ec)) img += ".gz";
      if (!fs::exists(img, ec))
        return input_error(fmt::format("{}: a NIfTI .hdr whose data file {} does not exist", name, img.string()));
      if (const uint64_t img_size = fs::file_size(img, ec); !ec && options.map_above > 0 && img_size > options.map_above) {
        // A large .img: used in place or decoded through the cache, which it keys.
        IFO_TRY(img_map, MappedFile::open(img));
        const bool gz = is_gzip(img_map->bytes());
        const DecodeCache img_cache = [&](scene::Volume g, const SliceDecoder& d, const fs::path&) { return cache(std::move(g), d, img); };
        IFO_TRY(v, read_nifti(bytes, name, img_map, gz, img_cache, &ni));
        fi.nifti = ni;
        fi.data_files.push_back(img);
        note_mapped(img, img_size, v.mapped == img_map ? &fi.notes : nullptr, progress);
        return v;
      }
      fi.data_files.push_back(img);
      IFO_TRY(raw, read_all(img, progress));
      if (is_gzip(raw)) {
        IFO_TRY(plain, gunzip_bounded(raw, uint64_t(raw.size()) * 1100 + (1u << 20), img.string()));
        raw = std::move(plain);
      }
      image = std::move(raw);
    }
    auto v = read_nifti(bytes, name, image, &ni);
    if (v) fi.nifti = ni;
    return v;
  }
  // DICM at byte 128 before a TIFF header at 0: Part 10 lets the preamble hold anything, and
  // "dual-personality" files put a TIFF header there so that TIFF viewers show a thumbnail.
  if (looks_like_dicom(bytes)) {
    fi.format = "DICOM";
    return read_dicom_series({DicomFile{name, bytes}}, name, options.channel);
  }
  if (looks_like_tiff(bytes)) {
    fi.format = "TIFF";
    return read_tiff_stack({TiffFile{name, bytes}}, name);
  }
  if (!bytes.empty() && std::to_integer<char>(bytes[0]) == '{') {
    // A sidecar opened directly.
    const std::string text = as_text(bytes);
    IFO_TRY(data_file, sidecar_data_file(text, file));
    if (data_file.empty()) return input_error(fmt::format("{}: a JSON sidecar needs \"raw\": the data file's name", name));
    if (fs::equivalent(data_file, file, ec)) return input_error(fmt::format("{}: the sidecar names itself as data", name));
    if (!fs::exists(data_file, ec))
      return input_error(fmt::format("{}: its data file {} does not exist", name, data_file.string()));
    fi.format = "raw";
    return read_raw_file(text, file, data_file, name, progress, options, fi, cache_dir);
  }
  const fs::path sidecar = file.string() + ".json";
  if (fs::exists(sidecar, ec)) {
    IFO_TRY(side, read_all(sidecar, progress));
    fi.format = "raw";
    return read_raw(as_text(side), bytes, name);
  }
  // Last: the weakest signature (a file meta group at offset 0).
  if (looks_like_dicom_without_preamble(bytes) || looks_like_dicom_dataset(bytes)) {
    fi.format = "DICOM";
    return read_dicom_series({DicomFile{name, bytes}}, name, options.channel);
  }
  return input_error(fmt::format("{}: not a volume format Interfero reads (NRRD, MetaImage, MRC/CCP4, NIfTI, TIFF, DICOM, raw "
                                 "with a JSON sidecar named {}.json)",
                                 name, file.filename().string()));
}

uint64_t VolumeReadOptions::default_map_above() {
  const long pages = sysconf(_SC_PHYS_PAGES), page = sysconf(_SC_PAGESIZE);
  return pages > 0 && page > 0 ? uint64_t(pages) * uint64_t(page) / 2 : (uint64_t(8) << 30);
}

}  // namespace interfero::io
