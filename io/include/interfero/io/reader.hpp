#pragma once
// A volume format as the tools see it: a name, a sniff of a source's content (never its suffix),
// the read, and the read options it honours. Every format is one (io/src/<format>.cpp defines its
// reader; io/src/builtin_readers.cpp lists them), and open_volume (io/volume_io.hpp) tries them in
// the registry's order. An option a reader does not honour is refused by name before it reads, so a
// `--channel` on a one-channel format says so instead of being dropped.
#include <functional>
#include <string>
#include <vector>

#include <interfero/core/error.hpp>
#include <interfero/io/source.hpp>
#include <interfero/scene/volume.hpp>

namespace interfero::io {

// How sure a sniff is. Every strong match wins over every weak one; among equals, the registry's
// order decides (a DICOM file's preamble may hold a TIFF header: DICOM is listed first).
enum class Match { none, weak, strong };

// The read options that select within a format's data (VolumeReadOptions); the others (mapping, the
// cache's folder) every reader honours.
enum ReadOption : unsigned {
  kChannel = 1,  // VolumeReadOptions::channel >= 0
  kLevel = 2,    // level > 0
  kTime = 4,     // time > 0
};

struct Reader {
  std::string name;         // "NRRD": VolumeFileInfo::format unless the read says more ("OME-Zarr")
  std::string description;  // what it reads, for the list of formats
  unsigned options = 0;     // the ReadOptions it honours
  std::function<Match(const Source&)> sniff;
  std::function<Result<scene::Volume>(Source&)> read;
};

class ReaderRegistry {
 public:
  // The formats Interfero reads, in their order.
  static const ReaderRegistry& builtin();

  void add(Reader reader) { readers_.push_back(std::move(reader)); }
  const std::vector<Reader>& readers() const { return readers_; }
  // The reader for `source` (null: none knows it).
  const Reader* find(const Source& source) const;
  // Finds the reader, refuses the options it does not honour, reads and names the format.
  Result<scene::Volume> read(Source& source) const;

 private:
  std::vector<Reader> readers_;
};

}  // namespace interfero::io
