#pragma once
// The formats Interfero reads: each defined in its format's file, listed in builtin_readers.cpp.
// Private to io/.
#include <interfero/io/reader.hpp>

namespace interfero::io {

Reader nrrd_reader();
Reader metaimage_reader();
Reader mrc_reader();
Reader nifti_reader();
Reader dicom_reader();
Reader tiff_reader();
Reader raw_reader();
Reader zarr_reader();
Reader slice_folder_reader();

}  // namespace interfero::io
