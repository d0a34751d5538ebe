#pragma once
// Image writers. Both write through an AtomicFile (core/atomic_file.hpp: a temporary of their
// own, fsync, rename), so a crash never leaves half a file and two writers never mix, and both refuse a path in `protected_inputs` (an output never overwrites an input).

#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include <interfero/core/error.hpp>

namespace interfero::io {

struct ImageChannel {
  std::string name;  // "R", "G", "B", "A", "opd", ...
  std::string unit;  // stored as the header attribute "unit.<name>"
  std::vector<float> values;
};

// 8-bit sRGB PNG from linear RGBA: each colour value is mapped linearly from [lo, hi] to [0, 1],
// clamped, then sRGB-encoded; alpha is written as opaque (the colour is already over the background).
Status write_png(const std::filesystem::path& file, int width, int height, const std::vector<float>& rgba, float lo,
                 float hi, const std::map<std::string, std::string>& text,
                 const std::vector<std::filesystem::path>& protected_inputs = {});

// OpenEXR, 32-bit float channels, ZIP compression, with string attributes in the header.
Status write_exr(const std::filesystem::path& file, int width, int height, const std::vector<ImageChannel>& channels,
                 const std::map<std::string, std::string>& attributes,
                 const std::vector<std::filesystem::path>& protected_inputs = {});

struct ExrImage {
  int width = 0, height = 0;
  std::map<std::string, std::vector<float>> channels;
  std::map<std::string, std::string> attributes;
};
Result<ExrImage> read_exr(const std::filesystem::path& file);

struct PngImage {
  int width = 0, height = 0;
  std::vector<uint8_t> rgba;  // 8-bit, 4 per pixel
};
Result<PngImage> read_png(const std::filesystem::path& file);
Status write_png_rgba8(const std::filesystem::path& file, const PngImage& img);

// True when the two paths name the same existing file (or the same path).
bool same_file(const std::filesystem::path& a, const std::filesystem::path& b);

}  // namespace interfero::io
