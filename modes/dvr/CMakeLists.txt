interfero_add_mode(dvr SOURCES dvr_mode.cpp)
target_link_libraries(ifo-mode-dvr PRIVATE interfero_mode_optics)
