#include <interfero/core/parse_number.hpp>
#include "builtin_readers.hpp"
#include <interfero/io/tiff.hpp>

#include <spdlog/spdlog.h>
#include <tiffio.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <memory>
#include <sstream>

#include "samples.hpp"

namespace interfero::io {

namespace {

// libtiff reports through global handlers; the last message of this thread names the problem.
thread_local std::string g_tiff_error;
void on_tiff_error(const char* module, const char* fmt_, va_list ap) {
  char buf[512];
  std::vsnprintf(buf, sizeof buf, fmt_, ap);
  g_tiff_error = module && *module ? std::string(module) + ": " + buf : std::string(buf);
}
void on_tiff_warning(const char*, const char*, va_list) {}

struct MemFile {
  std::span<const std::byte> b;
  uint64_t pos = 0;
};
tmsize_t mem_read(thandle_t h, void* out, tmsize_t n) {
  auto* m = static_cast<MemFile*>(h);
  if (n < 0 || m->pos >= m->b.size()) return 0;
  const uint64_t k = std::min<uint64_t>(uint64_t(n), m->b.size() - m->pos);
  std::memcpy(out, m->b.data() + m->pos, k);
  m->pos += k;
  return tmsize_t(k);
}
tmsize_t mem_write(thandle_t, void*, tmsize_t) { return 0; }
toff_t mem_seek(thandle_t h, toff_t off, int whence) {
  auto* m = static_cast<MemFile*>(h);
  uint64_t base = whence == SEEK_SET ? 0 : whence == SEEK_CUR ? m->pos : m->b.size();
  m->pos = base + off;  // (reads past the end return 0 bytes)
  return m->pos;
}
int mem_close(thandle_t) { return 0; }
toff_t mem_size(thandle_t h) { return static_cast<MemFile*>(h)->b.size(); }
int mem_map(thandle_t, void**, toff_t*) { return 0; }
void mem_unmap(thandle_t, void*, toff_t) {}

struct TiffCloser {
  void operator()(TIFF* t) const { TIFFClose(t); }
};

struct PageFormat {
  uint32_t width = 0, height = 0;
  detail::Sample sample = detail::Sample::U8;
  bool operator==(const PageFormat&) const = default;
};

Result<PageFormat> page_format(TIFF* t, const std::string& where) {
  PageFormat f;
  uint16_t bps = 1, spp = 1, fmt_ = SAMPLEFORMAT_UINT, planar = PLANARCONFIG_CONTIG;
  if (!TIFFGetField(t, TIFFTAG_IMAGEWIDTH, &f.width) || !TIFFGetField(t, TIFFTAG_IMAGELENGTH, &f.height))
    return input_error(fmt::format("{}: a TIFF page without image width and length", where));
  TIFFGetFieldDefaulted(t, TIFFTAG_BITSPERSAMPLE, &bps);
  TIFFGetFieldDefaulted(t, TIFFTAG_SAMPLESPERPIXEL, &spp);
  TIFFGetFieldDefaulted(t, TIFFTAG_SAMPLEFORMAT, &fmt_);
  TIFFGetFieldDefaulted(t, TIFFTAG_PLANARCONFIG, &planar);
  if (f.width < 1 || f.height < 1 || f.width > 1000000 || f.height > 1000000)
    return input_error(fmt::format("{}: page size {}x{} is not valid", where, f.width, f.height));
  if (spp != 1)
    return input_error(fmt::format("{}: {} samples per pixel; Interfero reads grey-level stacks (convert colour to one "
                                   "channel)",
                                   where, spp));
  using S = detail::Sample;
  if (fmt_ == SAMPLEFORMAT_UINT && bps == 8) f.sample = S::U8;
  else if (fmt_ == SAMPLEFORMAT_UINT && bps == 16) f.sample = S::U16;
  else if (fmt_ == SAMPLEFORMAT_UINT && bps == 32) f.sample = S::U32;
  else if (fmt_ == SAMPLEFORMAT_INT && bps == 8) f.sample = S::I8;
  else if (fmt_ == SAMPLEFORMAT_INT && bps == 16) f.sample = S::I16;
  else if (fmt_ == SAMPLEFORMAT_INT && bps == 32) f.sample = S::I32;
  else if (fmt_ == SAMPLEFORMAT_IEEEFP && bps == 32) f.sample = S::F32;
  else if (fmt_ == SAMPLEFORMAT_IEEEFP && bps == 64) f.sample = S::F64;
  else
    return input_error(fmt::format("{}: {}-bit samples of format {} are not supported (8/16/32-bit integers, 32/64-bit "
                                   "float)",
                                   where, bps, fmt_));
  return f;
}

// The page's samples, row by row, in the file's byte order decoded by libtiff to native.
Status read_page(TIFF* t, const PageFormat& f, std::vector<std::byte>& out, const std::string& where) {
  const uint64_t row = uint64_t(f.width) * uint64_t(detail::sample_bytes(f.sample));
  out.assign(row * f.height, std::byte{0});
  if (TIFFIsTiled(t)) {
    uint32_t tw = 0, th = 0;
    TIFFGetField(t, TIFFTAG_TILEWIDTH, &tw);
    TIFFGetField(t, TIFFTAG_TILELENGTH, &th);
    const tmsize_t ts = TIFFTileSize(t);
    if (tw == 0 || th == 0 || ts <= 0 || uint64_t(ts) < uint64_t(tw) * th * detail::sample_bytes(f.sample) ||
        uint64_t(ts) > (1ull << 31))
      return input_error(fmt::format("{}: invalid tile layout", where));
    std::vector<std::byte> tile(static_cast<size_t>(ts));
    const int nb = detail::sample_bytes(f.sample);
    for (uint32_t y = 0; y < f.height; y += th)
      for (uint32_t x = 0; x < f.width; x += tw) {
        if (TIFFReadTile(t, tile.data(), x, y, 0, 0) < 0)
          return input_error(fmt::format("{}: tile at {},{} cannot be decoded: {}", where, x, y, g_tiff_error));
        const uint32_t w = std::min(tw, f.width - x), h = std::min(th, f.height - y);
        for (uint32_t r = 0; r < h; ++r)
          std::memcpy(out.data() + (uint64_t(y) + r) * row + uint64_t(x) * nb, tile.data() + uint64_t(r) * tw * nb,
                      size_t(w) * nb);
      }
    return Ok{};
  }
  if (uint64_t(TIFFScanlineSize64(t)) < row) return input_error(fmt::format("{}: invalid strip layout", where));
  std::vector<std::byte> line(static_cast<size_t>(TIFFScanlineSize64(t)));
  for (uint32_t y = 0; y < f.height; ++y) {
    if (TIFFReadScanline(t, line.data(), y, 0) < 0)
      return input_error(fmt::format("{}: row {} cannot be decoded: {}", where, y, g_tiff_error));
    std::memcpy(out.data() + uint64_t(y) * row, line.data(), row);
  }
  return Ok{};
}

// ImageJ's "key=value" description lines.
std::string imagej_value(const std::string& desc, const std::string& key) {
  std::istringstream in(desc);
  std::string line;
  while (std::getline(in, line))
    if (line.rfind(key + "=", 0) == 0) return line.substr(key.size() + 1);
  return {};
}

// The first page's tags that give the spacing.
struct Tags {
  std::string desc;
  float xres = 0, yres = 0;
  uint16_t res_unit = RESUNIT_INCH;
};

Tags read_tags(TIFF* t) {
  Tags g;
  char* d = nullptr;
  if (TIFFGetField(t, TIFFTAG_IMAGEDESCRIPTION, &d) && d) g.desc = d;
  TIFFGetField(t, TIFFTAG_XRESOLUTION, &g.xres);
  TIFFGetField(t, TIFFTAG_YRESOLUTION, &g.yres);
  TIFFGetFieldDefaulted(t, TIFFTAG_RESOLUTIONUNIT, &g.res_unit);
  return g;
}

void set_spacing(scene::Volume& v, const Tags& g, size_t pages, const std::string& name) {
  const std::string& desc = g.desc;
  const float xres = g.xres, yres = g.yres;
  const uint16_t res_unit = g.res_unit;
  const bool imagej = desc.rfind("ImageJ=", 0) == 0;
  const bool has_res = std::isfinite(xres) && std::isfinite(yres) && xres > 0 && yres > 0;
  if (imagej) {
    const std::string unit = imagej_value(desc, "unit");
    const std::string spacing = imagej_value(desc, "spacing");
    const double sz = parse_double(spacing).value_or(0.0);  // (no spacing, or not a number: the pixel's)
    if (has_res) {
      v.spacing = {1.0 / xres, 1.0 / yres, std::isfinite(sz) && sz > 0 ? sz : 1.0 / xres};
      v.unit = unit.empty() || unit == "pixel" ? "voxel" : unit == "micron" || unit == "\\u00B5m" ? "um" : unit;
    }
  } else if (has_res && (res_unit == RESUNIT_INCH || res_unit == RESUNIT_CENTIMETER)) {
    const double mm = res_unit == RESUNIT_INCH ? 25.4 : 10.0;
    v.spacing = {mm / xres, mm / yres, mm / xres};
    v.unit = "mm";
    if (pages > 1) spdlog::warn("{}: the TIFF gives no slice spacing; z spacing taken equal to x", name);
  }
}

}  // namespace

bool looks_like_tiff(std::span<const std::byte> b) {
  if (b.size() < 8) return false;
  const char* c = reinterpret_cast<const char*>(b.data());
  return (c[0] == 'I' && c[1] == 'I' && (c[2] == 42 || c[2] == 43) && c[3] == 0) ||
         (c[0] == 'M' && c[1] == 'M' && c[2] == 0 && (c[3] == 42 || c[3] == 43));
}

Result<scene::Volume> read_tiff_stack(const std::vector<TiffFile>& files, const std::string& name) {
  if (files.empty()) return input_error(fmt::format("{}: no TIFF slices", name));
  TIFFSetErrorHandler(on_tiff_error);
  TIFFSetWarningHandler(on_tiff_warning);
  // A stack is bounded by what its bytes can decode to (deflate/LZW expand at most ~1000:1), so a
  // small file cannot make the reader allocate without bound.
  uint64_t input_bytes = 0;
  for (const auto& f : files) input_bytes += f.bytes.size();
  const uint64_t limit = input_bytes * 1100 + (1ull << 20);

  std::vector<std::vector<std::byte>> pages;
  PageFormat format;
  uint64_t decoded = 0;
  Tags tags;
  for (const auto& file : files) {
    if (!looks_like_tiff(file.bytes)) return input_error(fmt::format("{}: not a TIFF file", file.name));
    MemFile mem{file.bytes};
    g_tiff_error.clear();
    std::unique_ptr<TIFF, TiffCloser> t(TIFFClientOpen(file.name.c_str(), "rm", &mem, mem_read, mem_write, mem_seek,
                                                       mem_close, mem_size, mem_map, mem_unmap));
    if (!t) return input_error(fmt::format("{}: not a readable TIFF: {}", file.name, g_tiff_error));
    int page = 0;
    do {
      const std::string where = fmt::format("{} page {}", file.name, page + 1);
      IFO_TRY(f, page_format(t.get(), where));
      if (pages.empty()) {
        format = f;
        tags = read_tags(t.get());
      } else if (!(f == format)) {
        return input_error(fmt::format("{}: {}x{} {}-byte samples, unlike the first page's {}x{} {}-byte samples", where,
                                       f.width, f.height, detail::sample_bytes(f.sample), format.width, format.height,
                                       detail::sample_bytes(format.sample)));
      }
      decoded += uint64_t(f.width) * f.height * detail::sample_bytes(f.sample);
      if (decoded > limit)
        return input_error(fmt::format("{}: the pages claim more data ({} bytes) than the files can hold", name, decoded));
      if (pages.size() >= 1000000) return input_error(fmt::format("{}: more than a million pages", name));
      pages.emplace_back();
      IFO_TRY_STATUS(read_page(t.get(), f, pages.back(), where));
      ++page;
      // The next page's directory must read: a failure there is a damaged file, not the end.
      if (TIFFLastDirectory(t.get())) break;
      if (!TIFFReadDirectory(t.get()))
        return input_error(fmt::format("{}: page {} cannot be read: {}", file.name, page + 1, g_tiff_error));
    } while (true);
  }

  scene::Volume v;
  v.dims = {int64_t(format.width), int64_t(format.height), int64_t(pages.size())};
  v.type = detail::voxel_type_for(format.sample, {});
  v.data.resize(v.voxel_count() * scene::voxel_type_size(v.type));
  const uint64_t per_page = uint64_t(format.width) * format.height;
  for (size_t k = 0; k < pages.size(); ++k)
    detail::decode_samples(v, k * per_page, pages[k].data(), per_page, format.sample, false, {});

  set_spacing(v, tags, pages.size(), name);
  return v;
}

Result<scene::Volume> read_tiff(const std::shared_ptr<const MappedFile>& file, const std::string& name,
                                const DecodeCache& cache, bool* in_place) {
  TIFFSetErrorHandler(on_tiff_error);
  TIFFSetWarningHandler(on_tiff_warning);
  if (in_place) *in_place = false;
  if (!looks_like_tiff(file->bytes())) return input_error(fmt::format("{}: not a TIFF file", name));
  // libtiff's handle over the mapping, shared by the pass over the directories and the decoder.
  struct Open {
    MemFile mem;
    std::unique_ptr<TIFF, TiffCloser> t;
  };
  auto o = std::make_shared<Open>();
  o->mem = MemFile{file->bytes()};
  g_tiff_error.clear();
  o->t.reset(TIFFClientOpen(name.c_str(), "rm", &o->mem, mem_read, mem_write, mem_seek, mem_close, mem_size, mem_map,
                            mem_unmap));
  if (!o->t) return input_error(fmt::format("{}: not a readable TIFF: {}", name, g_tiff_error));
  TIFF* t = o->t.get();
  // Every page's format, and whether the pages' samples lie one after another, uncompressed, as the
  // engine keeps them: then the volume is the file's bytes from the first strip on.
  PageFormat format;
  Tags tags;
  int64_t pages = 0;
  bool contiguous = true;
  uint64_t first = 0, next = 0;
  do {
    const std::string where = fmt::format("{} page {}", name, pages + 1);
    IFO_TRY(f, page_format(t, where));
    if (pages == 0) {
      format = f;
      tags = read_tags(t);
    } else if (!(f == format)) {
      return input_error(fmt::format("{}: {}x{} {}-byte samples, unlike the first page's {}x{} {}-byte samples", where,
                                     f.width, f.height, detail::sample_bytes(f.sample), format.width, format.height,
                                     detail::sample_bytes(format.sample)));
    }
    if (++pages > 1000000) return input_error(fmt::format("{}: more than a million pages", name));
    uint16_t compression = COMPRESSION_NONE;
    TIFFGetFieldDefaulted(t, TIFFTAG_COMPRESSION, &compression);
    contiguous = contiguous && compression == COMPRESSION_NONE && !TIFFIsTiled(t) &&
                 detail::lies_as_kept(f.sample, TIFFIsByteSwapped(t) != 0, {});
    if (contiguous) {
      uint64_t *offsets = nullptr, *counts = nullptr;
      const uint32_t strips = TIFFNumberOfStrips(t);
      contiguous = strips > 0 && TIFFGetField(t, TIFFTAG_STRIPOFFSETS, &offsets) && TIFFGetField(t, TIFFTAG_STRIPBYTECOUNTS, &counts) &&
                   offsets && counts;
      if (pages == 1 && contiguous) first = next = offsets[0];
      const uint64_t page_start = next;
      for (uint32_t i = 0; contiguous && i < strips; ++i) {
        contiguous = offsets[i] == next;
        next += counts[i];
      }
      contiguous = contiguous && next - page_start == uint64_t(f.width) * f.height * uint64_t(detail::sample_bytes(f.sample));
    }
    if (TIFFLastDirectory(t)) break;
    if (!TIFFReadDirectory(t)) return input_error(fmt::format("{}: page {} cannot be read: {}", name, pages + 1, g_tiff_error));
  } while (true);

  scene::Volume v;
  v.dims = {int64_t(format.width), int64_t(format.height), pages};
  v.type = detail::voxel_type_for(format.sample, {});
  set_spacing(v, tags, size_t(pages), name);
  if (contiguous && next <= file->bytes().size() && detail::usable_in_place(format.sample, false, {}, first)) {
    v.mapped = file;
    v.mapped_offset = size_t(first);
    if (in_place) *in_place = true;
    return v;
  }
  if (!TIFFSetDirectory(t, 0)) return input_error(fmt::format("{}: page 1 cannot be read: {}", name, g_tiff_error));
  auto page = std::make_shared<std::vector<std::byte>>();
  const SliceDecoder decode = [o, page, format, name, file, type = v.type](int64_t z, std::byte* out) -> Status {
    TIFF* tt = o->t.get();
    const std::string where = fmt::format("{} page {}", name, z + 1);
    if (z > 0 && !TIFFReadDirectory(tt)) return input_error(fmt::format("{}: cannot be read: {}", where, g_tiff_error));
    IFO_TRY_STATUS(read_page(tt, format, *page, where));
    detail::decode_samples_to(out, type, page->data(), uint64_t(format.width) * format.height, format.sample, false, {});
    // The page's strips (or tiles) are done with: their pages of the file go.
    const bool tiled = TIFFIsTiled(tt);
    uint64_t *offsets = nullptr, *counts = nullptr;
    const uint32_t pieces = tiled ? TIFFNumberOfTiles(tt) : TIFFNumberOfStrips(tt);
    if (TIFFGetField(tt, tiled ? TIFFTAG_TILEOFFSETS : TIFFTAG_STRIPOFFSETS, &offsets) &&
        TIFFGetField(tt, tiled ? TIFFTAG_TILEBYTECOUNTS : TIFFTAG_STRIPBYTECOUNTS, &counts) && offsets && counts) {
      uint64_t lo = UINT64_MAX, hi = 0;
      for (uint32_t i = 0; i < pieces; ++i) {
        lo = std::min(lo, offsets[i]);
        hi = std::max(hi, offsets[i] + counts[i]);
      }
      if (hi > lo && hi <= file->bytes().size()) file->release(size_t(lo), size_t(hi - lo));
    }
    return Ok{};
  };
  return cache(std::move(v), decode, name);
}

Reader tiff_reader() {
  return {"TIFF", "TIFF", 0, [](const Source& s) { return looks_like_tiff(s.head()) ? Match::strong : Match::none; },
          [](Source& s) -> Result<scene::Volume> {
            if (s.large() && !s.gzip()) {
              IFO_TRY(mapping, s.mapping());
              bool in_place = false;
              IFO_TRY(v, read_tiff(mapping, s.name(), s.cache(), &in_place));
              s.note_mapped(s.path(), s.size(), in_place);
              return v;
            }
            IFO_TRY(bytes, s.content());
            return read_tiff_stack({TiffFile{s.name(), bytes}}, s.name());
          }};
}

}  // namespace interfero::io
