#pragma once
// Movies: H.264 in MP4 through Debian's libavcodec/libavformat (libx264). Frames are 8-bit RGBA
// (what the PNGs hold), converted to Y'CbCr 4:2:0 with the BT.709 matrix in limited range (the
// stream says so), the size cropped to even (4:2:0 needs it). Written through an AtomicFile (a temporary of its
// own, renamed when finished), so a run that stops leaves no half movie; an input of the run is never a target.
#include <filesystem>
#include <memory>
#include <vector>

#include <interfero/core/error.hpp>
#include <interfero/io/image_io.hpp>

namespace interfero::io {

struct MovieOptions {
  double fps = 24;  // frames per second
  int crf = 18;     // x264's constant rate factor: 0 (near lossless) to 51; 18 looks like the frames
};

class MovieWriter {
 public:
  // `width` x `height`: the frames' size (the movie's is cropped to even).
  static Result<std::unique_ptr<MovieWriter>> open(const std::filesystem::path& file, int width, int height,
                                                   const MovieOptions& options,
                                                   const std::vector<std::filesystem::path>& protected_inputs = {});
  ~MovieWriter();  // without finish(): the temporary is removed
  MovieWriter(const MovieWriter&) = delete;
  MovieWriter& operator=(const MovieWriter&) = delete;

  Status add(const PngImage& frame);
  // Flushes the encoder, writes the MP4's index and renames the temporary onto the file.
  Status finish();
  int frames() const;

  struct Impl;

 private:
  explicit MovieWriter(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace interfero::io
