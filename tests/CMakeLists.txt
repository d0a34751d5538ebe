# Test plugins (cmake/InterferoTests.cmake names them): built beside the tests, never into the
# product's modes folder.
foreach(p badabi oldabi smalltable noentry culltest weights)
  if(p STREQUAL "badabi")
    set(src plugins/bad_abi_mode.cpp)
  elseif(p STREQUAL "oldabi")
    set(src plugins/old_abi_mode.cpp)
  elseif(p STREQUAL "smalltable")
    set(src plugins/small_table_mode.cpp)
  elseif(p STREQUAL "noentry")
    set(src plugins/no_entry_mode.cpp)
  elseif(p STREQUAL "weights")
    set(src plugins/weights_mode.cpp)
  else()
    set(src plugins/culltest_mode.cpp)
  endif()
  add_library(ifo-test-mode-${p} MODULE ${src})
  target_include_directories(ifo-test-mode-${p} PRIVATE ${INTERFERO_MODE_INCLUDE_DIR})  # the SDK only
  target_link_libraries(ifo-test-mode-${p} PRIVATE nlohmann_json::nlohmann_json)
  if(p STREQUAL "culltest")
    target_link_libraries(ifo-test-mode-${p} PRIVATE interfero_mode_optics)
  endif()
  set_target_properties(ifo-test-mode-${p} PROPERTIES PREFIX "lib" OUTPUT_NAME "ifo-mode-${p}"
    LIBRARY_OUTPUT_DIRECTORY ${INTERFERO_TEST_PLUGIN_DIR} CXX_VISIBILITY_PRESET hidden)
endforeach()

interfero_test_binary(interfero_tests test-scratch GPU SOURCES
  render_helpers.cpp
  test_frame_graph.cpp test_scene.cpp test_volume.cpp test_nrrd.cpp test_plugin.cpp
  test_shader_compiler.cpp test_renderer.cpp test_golden.cpp test_cli.cpp test_tools.cpp test_readers.cpp
  test_formats.cpp test_reader_registry.cpp test_dicom_quirks.cpp test_bricks.cpp test_filter_weights.cpp test_medium.cpp test_occupancy.cpp test_cast_plan.cpp test_metaimage.cpp test_viewer.cpp test_hot_reload.cpp
  test_split.cpp test_split_reduce.cpp test_pyramid.cpp test_movie.cpp movie_check.cpp test_zarr.cpp
  faults/test_cache_faults.cpp
  faults/test_write_faults.cpp
  faults/test_values.cpp
  faults/test_device_and_geometry.cpp faults/test_geometry_readers.cpp
  test_opd_exact.cpp test_dopd_exact.cpp)
target_link_libraries(interfero_tests PRIVATE PkgConfig::LIBAV)
# The split render's test starts the tool under Open MPI's launcher.
find_package(MPI REQUIRED COMPONENTS C)
target_compile_definitions(interfero_tests PRIVATE INTERFERO_MPIEXEC="${MPIEXEC_EXECUTABLE}")

catch_discover_tests(interfero_tests
  PROPERTIES ENVIRONMENT "VK_LOADER_DEBUG=none"
  EXTRA_ARGS --warn NoAssertions)

# Slow tests (hidden Catch tags "[.slow]"): in the full suite, not in `./interfero test --quick`.
add_test(NAME out_of_core_2gib_raw COMMAND interfero_tests "[.slow]")
set_tests_properties(out_of_core_2gib_raw PROPERTIES LABELS slow TIMEOUT 900 ENVIRONMENT "VK_LOADER_DEBUG=none")

# The SDK end to end (issue: writing new modes): install, scaffold outside the tree, build against
# the prefix, render through INTERFERO_PLUGIN_PATH.
add_test(NAME sdk_out_of_tree_modes
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/sdk_check.sh ${CMAKE_BINARY_DIR} ${PROJECT_SOURCE_DIR} ${CMAKE_BINARY_DIR}/test-scratch/sdk)
set_tests_properties(sdk_out_of_tree_modes PROPERTIES TIMEOUT 600)

# The Python module from the build tree (Debian's python3, numpy, pytest; tests/python/).
if(INTERFERO_PYTHON)
  add_test(NAME python_module
    COMMAND /usr/bin/python3 -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/python)
  set_tests_properties(python_module PROPERTIES TIMEOUT 600
    ENVIRONMENT "PYTHONPATH=${CMAKE_BINARY_DIR}/python;VK_LOADER_DEBUG=none")
endif()

# The viewer answers real X input (xdotool under Xvfb).
add_test(NAME viewer_real_mouse_drag_orbits
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/viewer_input.sh $<TARGET_FILE:interfero> ${CMAKE_BINARY_DIR}/test-scratch/viewer-input)
set_tests_properties(viewer_real_mouse_drag_orbits PROPERTIES TIMEOUT 120)

# What the sanitizer build runs besides the readers' tests: the viewer's (a real window under Xvfb;
# INTERFERO_BIN is the sanitized binary with its modes) and the plugin boundary's, where a mode's
# leak or an unloaded mode's table used after dlclose would show.
interfero_test_binary(interfero_sanitized_tests test-scratch-sanitized GPU SOURCES
  render_helpers.cpp test_viewer.cpp test_plugin.cpp test_renderer.cpp movie_check.cpp)
target_link_libraries(interfero_sanitized_tests PRIVATE PkgConfig::LIBAV)
set_target_properties(interfero_sanitized_tests PROPERTIES EXCLUDE_FROM_ALL ON)

# The reader and scene tests alone (no device needed): what the sanitizer build runs.
interfero_test_binary(interfero_reader_tests test-scratch-readers SOURCES
  test_readers.cpp test_formats.cpp test_reader_registry.cpp test_dicom_quirks.cpp test_nrrd.cpp test_volume.cpp test_scene.cpp test_metaimage.cpp
  test_pyramid.cpp test_zarr.cpp
  faults/test_cache_faults.cpp faults/test_geometry_readers.cpp)
