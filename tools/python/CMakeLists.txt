# The Python module: `import interfero` from build/python (this tree) or from site-packages after
# `cmake --install`. Built against Debian's /usr/bin/python3 and its numpy, whatever python3 comes
# first on PATH (pinned below), through Debian's pybind11.
include(GNUInstallDirs)
set(Python3_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "The Python the module is built for (Debian's)")
find_package(Python3 REQUIRED COMPONENTS Interpreter Development.Module)
find_package(pybind11 CONFIG REQUIRED)

set(INTERFERO_PYTHON_DIR ${CMAKE_BINARY_DIR}/python/interfero)
pybind11_add_module(interfero_python module.cpp)
set_target_properties(interfero_python PROPERTIES OUTPUT_NAME _native LIBRARY_OUTPUT_DIRECTORY ${INTERFERO_PYTHON_DIR})
target_link_libraries(interfero_python PRIVATE interfero_session interfero_warnings)
# The modes and shaders the module's renders load (the interfero binary's, beside it).
add_dependencies(interfero_python interfero)

# The package's Python files, and where it finds the modes and shaders from this tree.
configure_file(interfero/__init__.py ${INTERFERO_PYTHON_DIR}/__init__.py COPYONLY)
file(WRITE ${INTERFERO_PYTHON_DIR}/_paths.py
     "# Written by CMake: where this build's modes and shaders are.\nMODES = '${INTERFERO_MODE_DIR}'\nSHADERS = '${INTERFERO_SHADER_DIR}'\n")

# Installed: beside Debian's own packages for this prefix, finding the installed modes and shaders.
set(_site ${CMAKE_INSTALL_LIBDIR}/python${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR}/dist-packages/interfero)
install(TARGETS interfero_python LIBRARY DESTINATION ${_site})
install(FILES interfero/__init__.py DESTINATION ${_site})
install(CODE "file(WRITE \"\$ENV{DESTDIR}\${CMAKE_INSTALL_PREFIX}/${_site}/_paths.py\"
  \"# Written by cmake --install.\\nMODES = '\${CMAKE_INSTALL_PREFIX}/${CMAKE_INSTALL_BINDIR}/modes'\\nSHADERS = '\${CMAKE_INSTALL_PREFIX}/${CMAKE_INSTALL_BINDIR}/shaders'\\n\")")
