#pragma once
// MetaImage (ITK's own format; 3D Slicer, elastix and many public CT and microscopy datasets): a
// `Key = Value` text header, either with the data after it in the same file (.mha, ElementDataFile =
// LOCAL) or beside it (.mhd + .raw/.zraw, a LIST of slice files, or a printf pattern with start,
// stop and step). NDims 2 (read as one slice) or 3; every ElementType; ElementSpacing (or
// ElementSize); either byte order; HeaderSize (-1: the data is the file's last bytes); zlib
// compression (CompressedData); several channels per voxel (refused with the count, or one picked);
// Offset, TransformMatrix and AnatomicalOrientation read and reported. MetaImage has no length
// unit: the field reads it as mm (ITK, 3D Slicer), and so does Interfero, saying so in the notes.
#include <array>
#include <cstddef>
#include <functional>
#include <span>
#include <string>
#include <vector>

#include <interfero/core/byte_buffer.hpp>
#include <interfero/core/error.hpp>
#include <interfero/scene/volume.hpp>

namespace interfero::io {

// The first header line is `Key = Value` with a key MetaImage defines, and ElementDataFile follows.
bool looks_like_metaimage(std::span<const std::byte> bytes);

struct MetaImageInfo {
  int ndims = 3;
  int channels = 1;
  std::array<double, 3> offset{0, 0, 0};
  std::array<double, 9> matrix{1, 0, 0, 0, 1, 0, 0, 0, 1};
  std::string orientation;          // AnatomicalOrientation, e.g. "RAI"
  std::string data_file;            // LOCAL, a file name, "LIST (n files)", a pattern
  bool compressed = false;
  std::vector<std::string> notes;   // for `info`: the 2-D reading, the unit, a transform
};

// Reads a data file the header names, relative to the header's folder (the tools read the file
// system; the fuzzer refuses every name).
using MetaFileReader = std::function<Result<ByteBuffer>(const std::string& name)>;

// `channel`: which channel of a multi-channel image to read (-1: refuse one).
Result<scene::Volume> read_metaimage(std::span<const std::byte> file, const std::string& name, const MetaFileReader& read,
                                     int channel = -1, MetaImageInfo* info = nullptr);

}  // namespace interfero::io
