cmake_minimum_required(VERSION 3.25)
project(Interfero VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(INTERFERO_WERROR "Treat warnings as errors" OFF)
option(INTERFERO_TESTS "Build the tests" ON)
option(INTERFERO_SANITIZE "Build everything with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(INTERFERO_FUZZ "Build only the engine, the readers and their libFuzzer targets (clang)" OFF)

if(INTERFERO_SANITIZE OR INTERFERO_FUZZ)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()
if(INTERFERO_FUZZ)
  add_compile_options(-fsanitize=fuzzer-no-link)  # coverage for the code under test
endif()

# Everything the tools run lands in one folder: the binary, its shaders and its modes,
# so that "the folder next to the binary" is a real place in the build tree too.
set(INTERFERO_BIN_DIR ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${INTERFERO_BIN_DIR})
set(INTERFERO_MODE_DIR ${INTERFERO_BIN_DIR}/modes)
set(INTERFERO_SHADER_DIR ${INTERFERO_BIN_DIR}/shaders)

add_library(interfero_warnings INTERFACE)
target_compile_options(interfero_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow -Wno-missing-field-initializers)
# GCC 12's -Wrestrict misfires on std::string concatenation at -O2 (GCC bug 105329).
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
  target_compile_options(interfero_warnings INTERFACE -Wno-restrict)
endif()
if(INTERFERO_WERROR)
  target_compile_options(interfero_warnings INTERFACE -Werror)
endif()

find_package(Vulkan REQUIRED)
find_package(glslang REQUIRED CONFIG)
find_package(Threads REQUIRED)
find_package(spdlog REQUIRED)
find_package(fmt REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(CLI11 REQUIRED)
find_package(PNG REQUIRED)
find_package(ZLIB REQUIRED)
find_package(OpenEXR REQUIRED)
find_package(glm REQUIRED)
find_package(TIFF REQUIRED)
find_package(glfw3 REQUIRED)
find_library(IMGUI_LIBRARY imgui REQUIRED)
find_library(STB_LIBRARY stb REQUIRED)  # Debian's libimgui.a uses the separate stb library
find_package(GDCM REQUIRED CONFIG)
find_library(NIFTI2_LIBRARY nifti2 REQUIRED)
find_library(ZNZ_LIBRARY znz REQUIRED)
find_path(NIFTI_INCLUDE_DIR nifti2_io.h PATH_SUFFIXES nifti REQUIRED)
# The file-format libraries, for io/ and for the tests that write files with them.
set(INTERFERO_FORMAT_LIBS TIFF::TIFF gdcmMSFF ${NIFTI2_LIBRARY} ${ZNZ_LIBRARY})

# A mode sees the plugin SDK and nothing else of the engine (engine/sdk/include).
set(INTERFERO_MODE_INCLUDE_DIR ${PROJECT_SOURCE_DIR}/engine/sdk/include)
include(cmake/InterferoMode.cmake)

if(INTERFERO_TESTS)
  enable_testing()  # before the modes, whose folders add tests of their own
  include(cmake/InterferoTests.cmake)
endif()

add_subdirectory(engine)
add_subdirectory(reference)
add_subdirectory(io)
if(INTERFERO_FUZZ)
  add_subdirectory(fuzz)
  return()
endif()
add_subdirectory(app)
add_subdirectory(modes)
add_subdirectory(ui)
add_subdirectory(tools/interfero)
option(INTERFERO_PYTHON "Build the Python module (pybind11, Debian's python3 and numpy)" ON)
if(INTERFERO_PYTHON)
  add_subdirectory(tools/python)
endif()

# The SDK: `cmake --install` puts the binary with its modes and shaders under bin/, the public
# headers under include/ (nothing from any src/), and a CMake package for out-of-tree modes.
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)
install(TARGETS interfero RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY ${INTERFERO_MODE_DIR}/ DESTINATION ${CMAKE_INSTALL_BINDIR}/modes FILES_MATCHING PATTERN "*.so")
# The build's shader folder: the engine's and the built-in modes' shared GLSL (modes/optics/shaders).
install(DIRECTORY ${INTERFERO_SHADER_DIR}/ DESTINATION ${CMAKE_INSTALL_BINDIR}/shaders)
# The public headers and the engine library (Interfero::engine): a mode needs only the plugin
# headers (it never links the engine); a program of its own (a host, a tool) links the engine.
install(DIRECTORY ${PROJECT_SOURCE_DIR}/engine/include/interfero DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(DIRECTORY ${PROJECT_SOURCE_DIR}/reference/include/interfero DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
# (the application's scene types and phantoms; its session, which joins the readers, is not installed)
install(FILES ${PROJECT_SOURCE_DIR}/app/include/interfero/app/scene_file.hpp ${PROJECT_SOURCE_DIR}/app/include/interfero/app/phantom.hpp
  ${PROJECT_SOURCE_DIR}/app/include/interfero/app/medium.hpp ${PROJECT_SOURCE_DIR}/app/include/interfero/app/framing.hpp
  DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/interfero/app)
# The plugin SDK has an include root of its own, so that a mode's include path holds nothing else.
install(DIRECTORY ${PROJECT_SOURCE_DIR}/engine/sdk/include/interfero DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/interfero-mode-sdk)
install(TARGETS interfero_engine interfero_core interfero_mode_sdk interfero_reference interfero_app EXPORT InterferoTargets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(EXPORT InterferoTargets NAMESPACE Interfero:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/Interfero)
configure_package_config_file(cmake/InterferoConfig.cmake.in ${CMAKE_BINARY_DIR}/InterferoConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/Interfero
  PATH_VARS CMAKE_INSTALL_INCLUDEDIR CMAKE_INSTALL_BINDIR)
write_basic_package_version_file(${CMAKE_BINARY_DIR}/InterferoConfigVersion.cmake COMPATIBILITY SameMajorVersion)
install(FILES ${CMAKE_BINARY_DIR}/InterferoConfig.cmake ${CMAKE_BINARY_DIR}/InterferoConfigVersion.cmake
  cmake/InterferoMode.cmake cmake/EmbedShaders.cmake DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/Interfero)

if(INTERFERO_TESTS)
  add_subdirectory(tests)
endif()
