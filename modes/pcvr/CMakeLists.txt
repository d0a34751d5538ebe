# The PCVR family: one mode class (pcvr_mode.hpp), two plugins — PCVR with one wavelength, and
# PCVR-MW with the wavelength interpolated over the screen from control points.
interfero_add_mode(pcvr SOURCES pcvr_mode.cpp pcvr_mode.hpp)
target_link_libraries(ifo-mode-pcvr PRIVATE interfero_mode_optics)
interfero_add_mode(pcvr-mw SOURCES pcvr_mw_mode.cpp pcvr_mode.hpp)
target_link_libraries(ifo-mode-pcvr-mw PRIVATE interfero_mode_optics)
if(INTERFERO_TESTS)
  interfero_plugin_tests(pcvr SOURCES tests/test_pcvr.cpp tests/test_pcvr_mw.cpp)
endif()
