#pragma once
// The compressed transfer syntaxes (JPEG, JPEG-LS, JPEG 2000, RLE), decoded by GDCM in a child
// process (private to io/). Debian builds GDCM with its assertions on, and damaged files keep
// reaching assertions and allocations no check of ours foresaw (fuzzing found a new one every few
// minutes after ten were fixed by checks): in a child, an abort costs one error line naming the
// file, never the process. Native pixel data never comes here (io/src/dicom_image.cpp decodes it).

#include <cstddef>
#include <span>
#include <string>
#include <vector>

#include <interfero/core/error.hpp>

#include "dicom_image.hpp"

namespace interfero::io::dicom {

struct CodecJob {
  std::string name;
  std::span<const std::byte> bytes;  // the file, up to the end of its data set
  const ImageHeader* header;         // what our own reading of its attributes says
};

struct Decoded {
  std::vector<std::byte> pixels;  // the samples, in the machine's byte order
  std::string photometric;        // as GDCM hands them over (its JPEG codec may turn YBR into RGB)
  bool planar = false;
};

// Every job's pixels, in one child process; the first failure is the error.
Result<std::vector<Decoded>> decode_compressed(const std::vector<CodecJob>& jobs, const std::string& name);

}  // namespace interfero::io::dicom
