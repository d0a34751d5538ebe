# libFuzzer targets for every reader (clang: -fsanitize=fuzzer,address,undefined). Run bounded and
# seeded by ./interfero test; seeds in fuzz/corpus/<reader>/.
foreach(r mrc raw nrrd nifti tiff dicom metaimage zarr)
  add_executable(fuzz_${r} fuzz_${r}.cpp)
  target_link_libraries(fuzz_${r} PRIVATE interfero_io interfero_core)  # no Vulkan, no glslang
  target_compile_options(fuzz_${r} PRIVATE -fsanitize=fuzzer)
  target_link_options(fuzz_${r} PRIVATE -fsanitize=fuzzer)
endforeach()
