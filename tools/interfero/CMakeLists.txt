# Dear ImGui's GLFW and Vulkan backends, built from the sources Debian ships with libimgui-dev
# (they are examples there, not part of libimgui.a; nothing of them is copied into this tree).
set(IMGUI_BACKENDS_DIR /usr/share/doc/libimgui-dev/examples/backends)
add_library(interfero_imgui_backends STATIC ${IMGUI_BACKENDS_DIR}/imgui_impl_glfw.cpp
            ${IMGUI_BACKENDS_DIR}/imgui_impl_vulkan.cpp)
target_include_directories(interfero_imgui_backends SYSTEM PUBLIC /usr/include/imgui PRIVATE /usr/include/imgui/backends)
target_link_libraries(interfero_imgui_backends PUBLIC ${IMGUI_LIBRARY} ${STB_LIBRARY} glfw Vulkan::Vulkan)

# The data the tools read instead of knowing modes by name: the bundled default scene and the
# benchmark's choices, embedded (the binary runs anywhere, as the installed SDK's does).
set(_assets ${PROJECT_SOURCE_DIR}/assets/scenes/default.json ${PROJECT_SOURCE_DIR}/assets/bench/bench.json)
set(_assets_header ${CMAKE_CURRENT_BINARY_DIR}/generated/embedded_assets.hpp)
string(REPLACE ";" "\\;" _assets_arg "${_assets}")
add_custom_command(OUTPUT ${_assets_header}
  COMMAND ${CMAKE_COMMAND} -DOUT=${_assets_header} -DNAMESPACE=embedded_assets "-DFILES=${_assets_arg}"
          -P ${PROJECT_SOURCE_DIR}/cmake/EmbedShaders.cmake
  DEPENDS ${_assets} ${PROJECT_SOURCE_DIR}/cmake/EmbedShaders.cmake
  COMMENT "embedding the default scene and the benchmark's choices")
add_executable(interfero main.cpp session.cpp storage_choice.cpp param_overrides.cpp phase_check.cpp commands.cpp sweep.cpp bench_readers.cpp bench_table.cpp
               assets.cpp viewer/viewer.cpp viewer/curve_editor.cpp viewer/slicer_view.cpp ${_assets_header})
target_include_directories(interfero PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_link_libraries(interfero PRIVATE interfero_io interfero_engine interfero_mode_optics CLI11::CLI11 interfero_imgui_backends
                      interfero_warnings)
# Modes are loaded at run time; building the tool builds them too.
get_property(_modes GLOBAL PROPERTY INTERFERO_MODES)
if(_modes)
  add_dependencies(interfero ${_modes})
endif()
