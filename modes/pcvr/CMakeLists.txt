interfero_add_mode(pcvr SOURCES pcvr_mode.cpp pcvr_mode.hpp)
target_link_libraries(ifo-mode-pcvr PRIVATE interfero_mode_optics)
