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
# The same image on a volume forced into bricks, and the slicer's slab honoured (links the engine).
add_executable(bricks_and_slab_check ${CMAKE_CURRENT_SOURCE_DIR}/../common/bricks_and_slab_check.cpp)
target_link_libraries(bricks_and_slab_check PRIVATE Interfero::engine Interfero::app)
target_compile_features(bricks_and_slab_check PRIVATE cxx_std_20)
add_test(NAME gradient_bricked_and_sliced COMMAND ${CMAKE_COMMAND} -E env INTERFERO_SHADER_DIR=${INTERFERO_SHADER_DIR}
         $<TARGET_FILE:bricks_and_slab_check> ${INTERFERO_MODE_DIR}/libifo-mode-gradient.so gradient 1e-5)
