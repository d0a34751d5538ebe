add_subdirectory(optics)
add_subdirectory(dvr)
add_subdirectory(pcvr)
add_subdirectory(dicvr)
