# Volume readers and image writers. Produces the engine's public volume type.
add_library(interfero_io STATIC src/nrrd.cpp src/mrc.cpp src/raw_sidecar.cpp src/volume_io.cpp src/image_io.cpp)
target_include_directories(interfero_io PUBLIC include)
target_link_libraries(interfero_io PUBLIC interfero_engine PRIVATE PNG::PNG ZLIB::ZLIB OpenEXR::OpenEXR interfero_warnings)
