# X-ray radiograph, written only against the installed SDK:
#   cmake -S examples/modes/xray -B build-xray -DCMAKE_PREFIX_PATH=<prefix> && cmake --build build-xray && ctest --test-dir build-xray
cmake_minimum_required(VERSION 3.25)
project(ifo_mode_xray LANGUAGES CXX)
find_package(nlohmann_json REQUIRED)
find_package(Interfero REQUIRED)
enable_testing()
interfero_add_mode(xray SOURCES xray_mode.cpp SHADERS shaders/xray_store.glsl)
add_test(NAME xray_renders_on_lavapipe
  COMMAND ${CMAKE_COMMAND} -E env INTERFERO_PLUGIN_PATH=${INTERFERO_MODE_DIR}
          ${INTERFERO_EXECUTABLE} --validate render --mode xray --size 64x48 --out ${CMAKE_BINARY_DIR}/test-out)
add_test(NAME xray_wrote_its_image COMMAND ${CMAKE_COMMAND} -E cat ${CMAKE_BINARY_DIR}/test-out/xray.exr)
set_tests_properties(xray_wrote_its_image PROPERTIES DEPENDS xray_renders_on_lavapipe)
# Against a CPU reference on a bricked volume with the slicer on (links the installed engine).
add_executable(test_xray test_xray.cpp)
target_link_libraries(test_xray PRIVATE Interfero::engine Interfero::app Interfero::reference)
target_compile_features(test_xray PRIVATE cxx_std_20)
add_test(NAME xray_matches_the_exact_integral_bricked_with_a_slab
  COMMAND ${CMAKE_COMMAND} -E env INTERFERO_SHADER_DIR=${INTERFERO_SHADER_DIR} $<TARGET_FILE:test_xray>
          ${INTERFERO_MODE_DIR}/libifo-mode-xray.so)
