# Volume readers, image writers and the movie writer (libavcodec/libavformat, through pkg-config).
# Produces the engine's public volume type.
find_package(PkgConfig REQUIRED)
pkg_check_modules(LIBAV REQUIRED IMPORTED_TARGET GLOBAL libavcodec libavformat libavutil)
# Zarr chunks' compressors (numcodecs' blosc and zstd).
pkg_check_modules(ZARR_CODECS REQUIRED IMPORTED_TARGET GLOBAL blosc libzstd)
# The decode cache's checksums (XXH3).
pkg_check_modules(XXHASH REQUIRED IMPORTED_TARGET GLOBAL libxxhash)
add_library(interfero_io STATIC src/nrrd.cpp src/mrc.cpp src/raw_sidecar.cpp src/volume_io.cpp src/image_io.cpp src/nifti.cpp
            src/tiff.cpp src/dicom.cpp src/dicom_dataset.cpp src/dicom_image.cpp src/dicom_codec.cpp
            src/metaimage.cpp src/decode_cache.cpp src/byte_stream.cpp src/pyramid_cache.cpp src/movie.cpp src/zarr.cpp
            src/zarr_codec.cpp src/zarr_rows.cpp src/source.cpp src/reader_registry.cpp src/builtin_readers.cpp
            src/slice_folder.cpp)
target_include_directories(interfero_io PUBLIC include)
target_link_libraries(interfero_io PUBLIC interfero_core PRIVATE PNG::PNG ZLIB::ZLIB OpenEXR::OpenEXR ${INTERFERO_FORMAT_LIBS}
                      PkgConfig::LIBAV PkgConfig::ZARR_CODECS PkgConfig::XXHASH
                      interfero_warnings)
# Third-party headers are system headers: their warnings are not ours to fix under -Werror.
target_include_directories(interfero_io SYSTEM PRIVATE ${NIFTI_INCLUDE_DIR} ${GDCM_INCLUDE_DIRS})
