# The same mode class as pcvr (modes/pcvr/pcvr_mode.hpp), lambda from control points.
interfero_add_mode(pcvr-mw SOURCES pcvr_mw_mode.cpp)
target_include_directories(ifo-mode-pcvr-mw PRIVATE ${PROJECT_SOURCE_DIR}/modes/pcvr)
target_link_libraries(ifo-mode-pcvr-mw PRIVATE interfero_mode_optics)
