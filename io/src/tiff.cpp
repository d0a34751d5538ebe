#include <interfero/core/parse_number.hpp>
#include <interfero/io/tiff.hpp>

#include <spdlog/spdlog.h>
#include <tiffio.h>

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
  std::string desc;
  float xres = 0, yres = 0;
  uint16_t res_unit = RESUNIT_INCH;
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
        char* d = nullptr;
        if (TIFFGetField(t.get(), TIFFTAG_IMAGEDESCRIPTION, &d) && d) desc = d;
        TIFFGetField(t.get(), TIFFTAG_XRESOLUTION, &xres);
        TIFFGetField(t.get(), TIFFTAG_YRESOLUTION, &yres);
        TIFFGetFieldDefaulted(t.get(), TIFFTAG_RESOLUTIONUNIT, &res_unit);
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
    if (pages.size() > 1) spdlog::warn("{}: the TIFF gives no slice spacing; z spacing taken equal to x", name);
  }
  return v;
}

}  // namespace interfero::io
