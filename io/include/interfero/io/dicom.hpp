#pragma once
// DICOM series: the files of a folder (or one multi-frame file), one image each, sorted
// by their position along the slice normal (ImagePositionPatient projected on the cross product
// of ImageOrientationPatient's row and column directions). Rescale slope/intercept are applied
// per slice (data becomes float32 then, e.g. Hounsfield units); spacing in mm from PixelSpacing
// and the slices' positions (SpacingBetweenSlices, else SliceThickness, for a single slice). Native
// pixel data is decoded here; compressed syntaxes by GDCM in a child process. Files are parsed from
// memory.

#include <cstddef>
#include <span>
#include <string>
#include <vector>

#include <interfero/core/error.hpp>
#include <interfero/scene/volume.hpp>

namespace interfero::io {

struct DicomFile {
  std::string name;
  std::span<const std::byte> bytes;
};

// The "DICM" marker after the 128-byte preamble.
bool looks_like_dicom(std::span<const std::byte> bytes);
// A file that starts with the file meta group itself (no preamble, no "DICM"; old writers): weaker
// evidence, so content detection asks it after every other format.
bool looks_like_dicom_without_preamble(std::span<const std::byte> bytes);
// A data set with no preamble and no file meta group (old archives): implicit VR little endian
// elements from byte 0. The weakest signature: content detection tries it last.
bool looks_like_dicom_dataset(std::span<const std::byte> bytes);
// `channel`: a colour image's channel (0 R, 1 G, 2 B); -1 reads its luminance (Rec. 709), with a warning.
Result<scene::Volume> read_dicom_series(const std::vector<DicomFile>& files, const std::string& name, int channel = -1);

}  // namespace interfero::io
