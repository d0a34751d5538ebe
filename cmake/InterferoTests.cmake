# The tests' build functions, included before the modes so that each mode folder declares its own
# test binary beside its plugin (as the SDK's out-of-tree example does, examples/modes/xray).

# Test plugins (tests/plugins): built beside the tests, never into the product's modes folder.
set(INTERFERO_TEST_PLUGIN_DIR ${CMAKE_BINARY_DIR}/test-plugins)
set(INTERFERO_TEST_PLUGINS ifo-test-mode-badabi ifo-test-mode-oldabi ifo-test-mode-smalltable ifo-test-mode-noentry
    ifo-test-mode-culltest ifo-test-mode-weights)

find_package(Catch2 REQUIRED)
include(Catch)

# interfero_test_binary(NAME SCRATCH [GPU] SOURCES ...): tests/test_main.cpp and SOURCES against the
# engine and the readers, with its own scratch folder; GPU ones also know the test plugins, the modes
# and the interfero binary (which they start).
function(interfero_test_binary name scratch)
  cmake_parse_arguments(T "GPU" "" "SOURCES" ${ARGN})
  add_executable(${name} ${PROJECT_SOURCE_DIR}/tests/test_main.cpp ${T_SOURCES})
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/tests)
  target_include_directories(${name} SYSTEM PRIVATE ${NIFTI_INCLUDE_DIR} ${GDCM_INCLUDE_DIRS})
  target_link_libraries(${name} PRIVATE interfero_io interfero_engine interfero_app interfero_reference interfero_mode_optics Catch2::Catch2
                        ZLIB::ZLIB ${INTERFERO_FORMAT_LIBS} interfero_warnings)
  target_compile_definitions(${name} PRIVATE INTERFERO_TEST_SCRATCH="${CMAKE_BINARY_DIR}/${scratch}"
                             INTERFERO_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  if(T_GPU)
    target_compile_definitions(${name} PRIVATE INTERFERO_TEST_PLUGIN_DIR="${INTERFERO_TEST_PLUGIN_DIR}"
                               INTERFERO_MODE_DIR="${INTERFERO_MODE_DIR}" INTERFERO_BIN="$<TARGET_FILE:interfero>")
    # (targets defined later, in tools/ and tests/: dependencies may name them before they exist)
    add_dependencies(${name} interfero ${INTERFERO_TEST_PLUGINS})
  endif()
endfunction()

# interfero_plugin_tests(LABEL SOURCES ...): a plugin's own test binary, interfero_tests_<LABEL>, on
# lavapipe under the validation layer, with the render helpers; its tests carry the ctest label
# LABEL (`ctest -L pcvr`, `./interfero test --mode pcvr`).
function(interfero_plugin_tests label)
  cmake_parse_arguments(T "" "" "SOURCES" ${ARGN})
  set(name interfero_tests_${label})
  interfero_test_binary(${name} test-scratch-${label} GPU SOURCES ${PROJECT_SOURCE_DIR}/tests/render_helpers.cpp ${T_SOURCES})
  # (the modes its tests render)
  add_dependencies(${name} ifo-mode-dvr ifo-mode-pcvr ifo-mode-pcvr-mw ifo-mode-dicvr ifo-mode-dicvr-mw)
  catch_discover_tests(${name} PROPERTIES ENVIRONMENT "VK_LOADER_DEBUG=none" LABELS ${label} EXTRA_ARGS --warn NoAssertions)
endfunction()
