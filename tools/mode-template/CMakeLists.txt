# The @NAME@ mode. Builds inside the Interfero tree (modes/@NAME@) or on its own against an
# installed SDK:  cmake -S . -B build -DCMAKE_PREFIX_PATH=<prefix>  &&  cmake --build build  &&  ctest --test-dir build
cmake_minimum_required(VERSION 3.25)
if(NOT COMMAND interfero_add_mode)
  project(ifo_mode_@NAME@ LANGUAGES CXX)
  find_package(nlohmann_json REQUIRED)
  find_package(Interfero REQUIRED)
  enable_testing()
  set(_standalone ON)
endif()

interfero_add_mode(@NAME@ SOURCES @NAME@_mode.cpp SHADERS shaders/@NAME@_channel.glsl shaders/@NAME@.comp)

# Its own lavapipe test: render with the mode under the Khronos validation layer (any message fails),
# then check that the image and its EXR were written.
if(_standalone)
  set(_interfero ${INTERFERO_EXECUTABLE})
else()
  set(_interfero $<TARGET_FILE:interfero>)
endif()
add_test(NAME @NAME@_renders_on_lavapipe
  COMMAND ${CMAKE_COMMAND} -E env INTERFERO_PLUGIN_PATH=${INTERFERO_MODE_DIR}
          ${_interfero} --validate render --mode @NAME@ --size 64x48 --out ${CMAKE_CURRENT_BINARY_DIR}/test-out)
add_test(NAME @NAME@_wrote_its_image
  COMMAND ${CMAKE_COMMAND} -E cat ${CMAKE_CURRENT_BINARY_DIR}/test-out/@NAME@.exr)
set_tests_properties(@NAME@_wrote_its_image PROPERTIES DEPENDS @NAME@_renders_on_lavapipe)
