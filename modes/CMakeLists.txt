add_subdirectory(dvr)
