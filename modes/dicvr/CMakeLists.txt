# The DICVR family: one mode class (dicvr_mode.hpp), two plugins — DICVR with one wavelength, and
# DICVR-MW with the wavelength interpolated over the screen from control points.
interfero_add_mode(dicvr SOURCES dicvr_mode.cpp dicvr_mode.hpp SHADERS shaders/pixel_difference.comp shaders/grid_difference.comp)
target_link_libraries(ifo-mode-dicvr PRIVATE interfero_mode_optics)
interfero_add_mode(dicvr-mw SOURCES dicvr_mw_mode.cpp dicvr_mode.hpp SHADERS shaders/pixel_difference.comp
                   shaders/grid_difference.comp SHADER_NAMESPACE dicvr)
target_link_libraries(ifo-mode-dicvr-mw PRIVATE interfero_mode_optics)
if(INTERFERO_TESTS)
  interfero_plugin_tests(dicvr SOURCES tests/test_dicvr.cpp tests/test_anisotropic.cpp tests/test_grid_twin.cpp
                         tests/test_dicvr_mw.cpp)
endif()
