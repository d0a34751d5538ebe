#pragma once
// One DICOM image (a slice, or a multi-frame object) from its data set (private to io/): the
// attributes that describe its pixels and where it lies, read and checked by us, and its samples
// turned into one slice of the engine's types. Native (uncompressed) pixel data is decoded here;
// a compressed syntax's is decoded by GDCM (in its child process, io/src/dicom.cpp) and handed in.

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include <interfero/core/error.hpp>

#include "dicom_dataset.hpp"
#include "samples.hpp"

namespace interfero::io::dicom {

struct ImageHeader {
  unsigned rows = 0, cols = 0, frames = 1;
  int samples = 1;            // a pixel's: 1 grey level, 3 colour
  int bits_allocated = 16, bits_stored = 16, high_bit = 15;
  bool is_signed = false;     // PixelRepresentation 1
  bool planar = false;        // PlanarConfiguration 1: a colour image's planes one after another
  std::string photometric;    // MONOCHROME1, MONOCHROME2, RGB, YBR_FULL, YBR_FULL_422
  bool float_data = false;    // Float (7FE0,0008) or Double Float (7FE0,0009) Pixel Data
  const Element* pixels = nullptr;
  double spacing[3] = {1, 1, 1};            // mm: columns, rows, and (one slice) its thickness
  double origin[3] = {0, 0, 0};             // ImagePositionPatient, mm
  double cosines[6] = {1, 0, 0, 0, 1, 0};   // ImageOrientationPatient: the row and column directions
  std::vector<detail::Rescale> rescale;     // one for the image, or one a frame
  std::vector<std::array<double, 3>> frame_positions;  // a multi-frame image's, one a frame (or none)
  bool dose_offsets = false;                // frame_positions from an RT dose's GridFrameOffsetVector

  uint64_t pixel_count() const { return uint64_t(rows) * cols * frames; }
  detail::Sample sample() const;
};

struct Slice {
  std::string name;
  unsigned dims[3] = {0, 0, 1};
  detail::Sample sample = detail::Sample::U8;
  detail::Rescale rescale;
  double spacing[3] = {1, 1, 1};
  double origin[3] = {0, 0, 0};
  double cosines[6] = {1, 0, 0, 0, 1, 0};
  double position = 0;  // along the slice normal
  std::vector<std::byte> pixels;
  int colour = 0;         // 1: a colour image's luminance, 2: one of its channels
  int frames_sorted = 0;  // a multi-frame image ordered by its frames' positions: 1, with uneven gaps 2
};

// The image attributes of a walked data set, checked against each other.
Result<ImageHeader> read_header(const DataSet& ds, std::span<const std::byte> file, const std::string& name);

// The bytes native pixel data must hold at least.
uint64_t native_bytes(const ImageHeader& h);

// A slice from the image's samples: `data` holds them as stored (native pixel data, in the data
// set's byte order `big`) or as a codec decoded them (machine order), `photometric` and `planar`
// as they are now (a codec may have turned YBR into RGB). `channel`: a colour image's channel
// (0 R, 1 G, 2 B), or -1 for its luminance.
Result<Slice> make_slice(const ImageHeader& h, std::span<const std::byte> data, bool big, const std::string& photometric,
                         bool planar, bool from_codec, int channel, const std::string& name);

}  // namespace interfero::io::dicom
