interfero_add_mode(pcvr SOURCES pcvr_mode.cpp pcvr_mode.hpp)
