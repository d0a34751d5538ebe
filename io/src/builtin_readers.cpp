#include "builtin_readers.hpp"

namespace interfero::io {

const ReaderRegistry& ReaderRegistry::builtin() {
  static const ReaderRegistry registry = [] {
    ReaderRegistry r;
    // (the order settles equal matches: DICOM before TIFF, for a preamble holding a TIFF header;
    // the sidecar's raw data after every format that names itself in its bytes)
    for (auto make : {nrrd_reader, metaimage_reader, mrc_reader, nifti_reader, dicom_reader, tiff_reader, raw_reader,
                      zarr_reader, slice_folder_reader})
      r.add(make());
    return r;
  }();
  return registry;
}

}  // namespace interfero::io
