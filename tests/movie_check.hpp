#pragma once
// Movies read back in the tests (libavcodec): what `render --movie` and the viewer's recording wrote.
#include <filesystem>
#include <vector>

#include <interfero/io/image_io.hpp>

namespace interfero::test {

// Every frame of the file's video stream (H.264, 4:2:0) as 8-bit R'G'B' (BT.709 limited range back
// to full); a failure to read is a failed REQUIRE.
std::vector<io::PngImage> decode_movie(const std::filesystem::path& file);
// PSNR of the RGB bytes over the movie frame's (even-cropped) size, dB (99 when equal).
double psnr(const io::PngImage& png, const io::PngImage& movie);

}  // namespace interfero::test
