# ui/: the interactive viewer, over the application's session (app/):
#   interfero_viewer   the interactive viewer: the presenter (swapchain), the viewer model (the only
#                      code that edits the scene and the renderer), interaction (mouse and keys to
#                      intents), the panel (Dear ImGui, generated from the modes' parameter schemas)
#                      and the script interpreter that drives the model in tests.
# tools/interfero keeps the command line.

# Dear ImGui's GLFW and Vulkan backends, built from the sources Debian ships with libimgui-dev
# (they are examples there, not part of libimgui.a; nothing of them is copied into this tree).
set(IMGUI_BACKENDS_DIR /usr/share/doc/libimgui-dev/examples/backends)
add_library(interfero_imgui_backends STATIC ${IMGUI_BACKENDS_DIR}/imgui_impl_glfw.cpp
            ${IMGUI_BACKENDS_DIR}/imgui_impl_vulkan.cpp)
target_include_directories(interfero_imgui_backends SYSTEM PUBLIC /usr/include/imgui PRIVATE /usr/include/imgui/backends)
target_link_libraries(interfero_imgui_backends PUBLIC ${IMGUI_LIBRARY} ${STB_LIBRARY} glfw Vulkan::Vulkan)

add_library(interfero_viewer STATIC viewer/viewer.cpp viewer/viewer_loading.cpp viewer/viewer_recording.cpp viewer/presenter.cpp viewer/viewer_model.cpp
            viewer/interaction.cpp viewer/panel.cpp viewer/script.cpp
            viewer/curve_editor.cpp viewer/slicer_view.cpp viewer/notices.cpp)
target_include_directories(interfero_viewer PUBLIC include)
target_link_libraries(interfero_viewer PUBLIC interfero_session PRIVATE interfero_imgui_backends interfero_warnings)
