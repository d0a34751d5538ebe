# app/: the application over the engine, in two libraries, one on the other:
#   interfero_app      the scene file (parsing, the PNG auto-contrast, lenses as the file states
#                      them), the bundled phantoms, the medium's estimate and the default camera's
#                      framing: what the application decides, which the engine does not;
#   interfero_session  a scene opened on a device — options (the command line's), load (the volume
#                      read, no device), start (the modes loaded, the renderer set up, the camera
#                      framed) and outputs (the files a session writes): what `render`, `bench`, the
#                      Python module and the viewer share; no window.
add_library(interfero_app STATIC src/scene_file.cpp src/phantom.cpp src/medium.cpp src/framing.cpp)
target_include_directories(interfero_app PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
                           $<INSTALL_INTERFACE:include>)
target_link_libraries(interfero_app PUBLIC interfero_engine PRIVATE $<BUILD_INTERFACE:interfero_warnings>)
set_target_properties(interfero_app PROPERTIES EXPORT_NAME app)
add_library(Interfero::app ALIAS interfero_app)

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

add_library(interfero_session STATIC src/session/session.cpp src/session/options.cpp src/session/load.cpp
            src/session/start.cpp src/session/outputs.cpp src/session/index_map_spec.cpp src/session/storage_choice.cpp
            src/session/param_overrides.cpp src/session/phase_check.cpp src/session/assets.cpp
            src/session/opd_difference.cpp ${_assets_header})
target_include_directories(interfero_session PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_link_libraries(interfero_session PUBLIC interfero_app interfero_io interfero_engine PRIVATE interfero_warnings)
