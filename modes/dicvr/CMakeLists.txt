interfero_add_mode(dicvr SOURCES dicvr_mode.cpp dicvr_mode.hpp SHADERS shaders/pixel_difference.comp shaders/grid_difference.comp)
target_link_libraries(ifo-mode-dicvr PRIVATE interfero_mode_optics)
