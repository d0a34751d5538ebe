# Gradient illustration (schlieren-like), written only against the installed SDK.
cmake_minimum_required(VERSION 3.25)
project(ifo_mode_gradient LANGUAGES CXX)
find_package(nlohmann_json REQUIRED)
find_package(Interfero REQUIRED)
enable_testing()
interfero_add_mode(gradient SOURCES gradient_mode.cpp SHADERS shaders/gradient_channel.glsl)
add_test(NAME gradient_renders_on_lavapipe
  COMMAND ${CMAKE_COMMAND} -E env INTERFERO_PLUGIN_PATH=${INTERFERO_MODE_DIR}
          ${INTERFERO_EXECUTABLE} --validate render --mode gradient --size 64x48 --out ${CMAKE_BINARY_DIR}/test-out)
add_test(NAME gradient_wrote_its_image COMMAND ${CMAKE_COMMAND} -E cat ${CMAKE_BINARY_DIR}/test-out/gradient.exr)
set_tests_properties(gradient_wrote_its_image PROPERTIES DEPENDS gradient_renders_on_lavapipe)
