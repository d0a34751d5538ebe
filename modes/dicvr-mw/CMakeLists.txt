# The same mode class as dicvr (modes/dicvr/dicvr_mode.hpp), lambda from control points.
interfero_add_mode(dicvr-mw SOURCES dicvr_mw_mode.cpp SHADERS ../dicvr/shaders/pixel_difference.comp ../dicvr/shaders/grid_difference.comp SHADER_NAMESPACE dicvr)
target_include_directories(ifo-mode-dicvr-mw PRIVATE ${PROJECT_SOURCE_DIR}/modes/dicvr)
target_link_libraries(ifo-mode-dicvr-mw PRIVATE interfero_mode_optics)
