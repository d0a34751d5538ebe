interfero_add_mode(dicvr SOURCES dicvr_mode.cpp SHADERS shaders/pixel_difference.comp)
