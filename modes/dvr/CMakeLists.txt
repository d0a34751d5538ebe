interfero_add_mode(dvr SOURCES dvr_mode.cpp)
