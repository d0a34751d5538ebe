# Maximum-intensity projection, written only against the installed SDK:
#   cmake -S examples/modes/mip -B build-mip -DCMAKE_PREFIX_PATH=<prefix> && cmake --build build-mip && ctest --test-dir build-mip
cmake_minimum_required(VERSION 3.25)
project(ifo_mode_mip LANGUAGES CXX)
find_package(nlohmann_json REQUIRED)
find_package(Interfero REQUIRED)
enable_testing()
interfero_add_mode(mip SOURCES mip_mode.cpp SHADERS shaders/mip_channel.glsl shaders/grey.comp)
add_test(NAME mip_renders_on_lavapipe
  COMMAND ${CMAKE_COMMAND} -E env INTERFERO_PLUGIN_PATH=${INTERFERO_MODE_DIR}
          ${INTERFERO_EXECUTABLE} --validate render --mode mip --size 64x48 --out ${CMAKE_BINARY_DIR}/test-out)
add_test(NAME mip_wrote_its_image COMMAND ${CMAKE_COMMAND} -E cat ${CMAKE_BINARY_DIR}/test-out/mip.exr)
set_tests_properties(mip_wrote_its_image PROPERTIES DEPENDS mip_renders_on_lavapipe)
