#include <interfero/io/image_io.hpp>

#include <ImfChannelList.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfInputFile.h>
#include <ImfOutputFile.h>
#include <ImfStringAttribute.h>
#include <png.h>
#include <unistd.h>

#include <interfero/core/atomic_file.hpp>

#include <algorithm>
#include <cmath>
#include <csetjmp>
#include <cerrno>
#include <cstdio>
#include <cstring>

namespace interfero::io {

namespace fs = std::filesystem;

bool same_file(const fs::path& a, const fs::path& b) {
  std::error_code ec;
  if (fs::exists(a, ec) && fs::exists(b, ec)) return fs::equivalent(a, b, ec);
  return fs::weakly_canonical(a, ec) == fs::weakly_canonical(b, ec);
}

namespace {

Status check_protected(const fs::path& file, const std::vector<fs::path>& inputs) {
  for (const auto& in : inputs)
    if (!in.empty() && same_file(file, in))
      return input_error(fmt::format("{}: refusing to overwrite an input file", file.string()));
  return Ok{};
}

uint8_t srgb8(double linear) {
  const double c = std::clamp(linear, 0.0, 1.0);
  const double s = c <= 0.0031308 ? 12.92 * c : 1.055 * std::pow(c, 1.0 / 2.4) - 0.055;
  return uint8_t(std::lround(s * 255.0));
}

// libpng reports an error by calling this, which must not return: the message is kept for the one
// line the caller reports (libpng's default prints its own line first).
struct PngFailure {
  std::jmp_buf jump;
  std::string message;
};
extern "C" void png_failed(png_structp png, png_const_charp message) {
  auto* f = static_cast<PngFailure*>(png_get_error_ptr(png));
  f->message = message ? message : "libpng failed";
  std::longjmp(f->jump, 1);
}
extern "C" void png_warned(png_structp, png_const_charp) {}

Status write_png_rows(const fs::path& file, int width, int height, const std::vector<uint8_t>& rgba8,
                      const std::map<std::string, std::string>& text) {
  IFO_TRY(out, AtomicFile::create(file));
  // (its own descriptor for stdio, so that fclose's failure is seen before the commit)
  const int dup_fd = ::dup(out.fd());
  FILE* fp = dup_fd >= 0 ? ::fdopen(dup_fd, "wb") : nullptr;
  if (!fp) {
    if (dup_fd >= 0) ::close(dup_fd);
    return input_error(fmt::format("{}: cannot be written ({})", file.string(), std::strerror(errno)));
  }
  // (made before setjmp: nothing with a destructor is created between it and a longjmp)
  std::vector<png_text> texts;
  for (const auto& [k, v] : text) {
    png_text t{};
    t.compression = PNG_TEXT_COMPRESSION_NONE;
    t.key = const_cast<char*>(k.c_str());
    t.text = const_cast<char*>(v.c_str());
    texts.push_back(t);
  }
  PngFailure failure;
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, &failure, png_failed, png_warned);
  png_infop info = png ? png_create_info_struct(png) : nullptr;
  if (!png || !info || setjmp(failure.jump)) {
    png_destroy_write_struct(&png, &info);
    // (a write that failed sets errno: "File too large", "No space left on device")
    const int e = errno;
    std::fclose(fp);
    const std::string why = failure.message.empty() ? "libpng failed" : failure.message;
    return input_error(fmt::format("{}: cannot be written ({}{}{})", file.string(), why, e ? ": " : "", e ? std::strerror(e) : ""));
  }
  png_init_io(png, fp);
  png_set_IHDR(png, info, png_uint_32(width), png_uint_32(height), 8, PNG_COLOR_TYPE_RGBA, PNG_INTERLACE_NONE,
               PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  png_set_sRGB_gAMA_and_cHRM(png, info, PNG_sRGB_INTENT_PERCEPTUAL);
  if (!texts.empty()) png_set_text(png, info, texts.data(), int(texts.size()));
  errno = 0;
  png_write_info(png, info);
  for (int y = 0; y < height; ++y)
    png_write_row(png, const_cast<png_bytep>(rgba8.data() + size_t(4) * width * y));
  png_write_end(png, nullptr);
  png_destroy_write_struct(&png, &info);
  // (stdio buffers: the last bytes reach the file here, and so may its failure)
  const bool flushed = std::fflush(fp) == 0;
  const int e = errno;
  if (std::fclose(fp) != 0 || !flushed)
    return input_error(fmt::format("{}: cannot be written ({})", file.string(), std::strerror(flushed ? errno : e)));
  return out.commit();
}

}  // namespace

Status write_png(const fs::path& file, int width, int height, const std::vector<float>& rgba, float lo, float hi,
                 const std::map<std::string, std::string>& text, const std::vector<fs::path>& protected_inputs) {
  IFO_TRY_STATUS(check_protected(file, protected_inputs));
  std::vector<uint8_t> out(size_t(4) * width * height);
  const double scale = hi > lo ? 1.0 / (double(hi) - double(lo)) : 1.0;
  for (size_t i = 0; i < size_t(width) * height; ++i) {
    for (int c = 0; c < 3; ++c) out[4 * i + c] = srgb8((double(rgba[4 * i + c]) - lo) * scale);
    out[4 * i + 3] = 255;
  }
  return write_png_rows(file, width, height, out, text);
}

Status write_png_rgba8(const fs::path& file, const PngImage& img) { return write_png_rows(file, img.width, img.height, img.rgba, {}); }

Result<PngImage> read_png(const fs::path& file) {
  png_image image{};
  image.version = PNG_IMAGE_VERSION;
  if (!png_image_begin_read_from_file(&image, file.c_str()))
    return input_error(fmt::format("{}: cannot be read as PNG ({})", file.string(), image.message));
  image.format = PNG_FORMAT_RGBA;
  PngImage out;
  out.width = int(image.width);
  out.height = int(image.height);
  out.rgba.resize(PNG_IMAGE_SIZE(image));
  if (!png_image_finish_read(&image, nullptr, out.rgba.data(), 0, nullptr)) {
    png_image_free(&image);
    return input_error(fmt::format("{}: cannot be read as PNG ({})", file.string(), image.message));
  }
  return out;
}

Status write_exr(const fs::path& file, int width, int height, const std::vector<ImageChannel>& channels,
                 const std::map<std::string, std::string>& attributes, const std::vector<fs::path>& protected_inputs) {
  IFO_TRY_STATUS(check_protected(file, protected_inputs));
  for (const auto& ch : channels)
    IFO_CHECK(ch.values.size() == size_t(width) * height, "EXR channel {} has {} values for {}x{}", ch.name,
              ch.values.size(), width, height);
  IFO_TRY(out, AtomicFile::create(file));
  // OpenEXR reports failures by throwing: this one spot turns them into a value. It opens the
  // temporary by name (the same inode, whose lock `out` holds).
  try {
    Imf::Header header(width, height);
    header.compression() = Imf::ZIP_COMPRESSION;
    for (const auto& [k, v] : attributes) header.insert(k, Imf::StringAttribute(v));
    for (const auto& ch : channels) {
      header.channels().insert(ch.name, Imf::Channel(Imf::FLOAT));
      if (!ch.unit.empty()) header.insert("unit." + ch.name, Imf::StringAttribute(ch.unit));
    }
    Imf::FrameBuffer fb;
    for (const auto& ch : channels) {
      fb.insert(ch.name, Imf::Slice(Imf::FLOAT, (char*)ch.values.data(), sizeof(float), sizeof(float) * width));
    }
    Imf::OutputFile exr(out.temporary().c_str(), header);
    exr.setFrameBuffer(fb);
    exr.writePixels(height);
  } catch (const std::exception& e) {
    return input_error(fmt::format("{}: cannot be written as EXR: {}", file.string(), e.what()));
  }
  return out.commit();
}

Result<ExrImage> read_exr(const fs::path& file) {
  try {
    Imf::InputFile in(file.c_str());
    const auto& h = in.header();
    const auto dw = h.dataWindow();
    ExrImage img;
    img.width = dw.max.x - dw.min.x + 1;
    img.height = dw.max.y - dw.min.y + 1;
    Imf::FrameBuffer fb;
    for (auto it = h.channels().begin(); it != h.channels().end(); ++it) {
      auto& v = img.channels[it.name()];
      v.resize(size_t(img.width) * img.height);
      fb.insert(it.name(), Imf::Slice(Imf::FLOAT, (char*)(v.data() - dw.min.x - dw.min.y * img.width), sizeof(float),
                                      sizeof(float) * img.width));
    }
    in.setFrameBuffer(fb);
    in.readPixels(dw.min.y, dw.max.y);
    for (auto it = h.begin(); it != h.end(); ++it)
      if (const auto* s = dynamic_cast<const Imf::StringAttribute*>(&it.attribute())) img.attributes[it.name()] = s->value();
    return img;
  } catch (const std::exception& e) {
    return input_error(fmt::format("{}: cannot be read as EXR: {}", file.string(), e.what()));
  }
}

}  // namespace interfero::io
