# ui/: what a user holds in their hands. Two libraries, one on the other:
#   interfero_session  a scene opened on a device (the volume read, the modes loaded, the renderer),
#                      the command line's overrides, and the files a session writes: what `render`,
#                      `bench` and the viewer share; no window.
#   interfero_viewer   the interactive viewer: the presenter (swapchain), the viewer model (the only
#                      code that edits the scene and the renderer), interaction (mouse and keys to
#                      intents), the panel (Dear ImGui, generated from the modes' parameter schemas)
#                      and the script interpreter that drives the model in tests.
# tools/interfero keeps the command line.

# The data the session reads instead of knowing modes by name: the bundled default scene and the
# benchmark's choices, embedded (the binary runs anywhere, as the installed SDK's does).
set(_assets ${PROJECT_SOURCE_DIR}/assets/scenes/default.json ${PROJECT_SOURCE_DIR}/assets/bench/bench.json)
set(_assets_header ${CMAKE_CURRENT_BINARY_DIR}/generated/embedded_assets.hpp)
string(REPLACE ";" "\\;" _assets_arg "${_assets}")
add_custom_command(OUTPUT ${_assets_header}
  COMMAND ${CMAKE_COMMAND} -DOUT=${_assets_header} -DNAMESPACE=embedded_assets "-DFILES=${_assets_arg}"
          -P ${PROJECT_SOURCE_DIR}/cmake/EmbedShaders.cmake
  DEPENDS ${_assets} ${PROJECT_SOURCE_DIR}/cmake/EmbedShaders.cmake
  COMMENT "embedding the default scene and the benchmark's choices")

add_library(interfero_session STATIC session/session.cpp session/storage_choice.cpp session/param_overrides.cpp
            session/phase_check.cpp session/assets.cpp session/opd_difference.cpp ${_assets_header})
target_include_directories(interfero_session PUBLIC include PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_link_libraries(interfero_session PUBLIC interfero_io interfero_engine PRIVATE interfero_warnings)

# Dear ImGui's GLFW and Vulkan backends, built from the sources Debian ships with libimgui-dev
# (they are examples there, not part of libimgui.a; nothing of them is copied into this tree).
set(IMGUI_BACKENDS_DIR /usr/share/doc/libimgui-dev/examples/backends)
add_library(interfero_imgui_backends STATIC ${IMGUI_BACKENDS_DIR}/imgui_impl_glfw.cpp
            ${IMGUI_BACKENDS_DIR}/imgui_impl_vulkan.cpp)
target_include_directories(interfero_imgui_backends SYSTEM PUBLIC /usr/include/imgui PRIVATE /usr/include/imgui/backends)
target_link_libraries(interfero_imgui_backends PUBLIC ${IMGUI_LIBRARY} ${STB_LIBRARY} glfw Vulkan::Vulkan)

add_library(interfero_viewer STATIC viewer/viewer.cpp viewer/presenter.cpp viewer/viewer_model.cpp
            viewer/interaction.cpp viewer/panel.cpp viewer/script.cpp
            viewer/curve_editor.cpp viewer/slicer_view.cpp viewer/notices.cpp)
target_link_libraries(interfero_viewer PUBLIC interfero_session PRIVATE interfero_imgui_backends interfero_warnings)
