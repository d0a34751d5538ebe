# Dear ImGui's GLFW and Vulkan backends, built from the sources Debian ships with libimgui-dev
# (they are examples there, not part of libimgui.a; nothing of them is copied into this tree).
set(IMGUI_BACKENDS_DIR /usr/share/doc/libimgui-dev/examples/backends)
add_library(interfero_imgui_backends STATIC ${IMGUI_BACKENDS_DIR}/imgui_impl_glfw.cpp
            ${IMGUI_BACKENDS_DIR}/imgui_impl_vulkan.cpp)
target_include_directories(interfero_imgui_backends SYSTEM PUBLIC /usr/include/imgui PRIVATE /usr/include/imgui/backends)
target_link_libraries(interfero_imgui_backends PUBLIC ${IMGUI_LIBRARY} ${STB_LIBRARY} glfw Vulkan::Vulkan)

add_executable(interfero main.cpp session.cpp commands.cpp sweep.cpp bench_readers.cpp bench_table.cpp viewer/viewer.cpp
               viewer/curve_editor.cpp viewer/slicer_view.cpp)
target_link_libraries(interfero PRIVATE interfero_io interfero_engine interfero_mode_optics CLI11::CLI11 interfero_imgui_backends
                      interfero_warnings)
# Modes are loaded at run time; building the tool builds them too.
get_property(_modes GLOBAL PROPERTY INTERFERO_MODES)
if(_modes)
  add_dependencies(interfero ${_modes})
endif()
