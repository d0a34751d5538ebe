# interfero_add_mode(NAME SOURCES...): builds modes/<NAME> as the plugin libifo-mode-<NAME>.so in the
# folder the engine searches next to the binary. A mode sees only the engine's public headers.
function(interfero_add_mode name)
  cmake_parse_arguments(ARG "" "" "SOURCES" ${ARGN})
  set(target ifo-mode-${name})
  add_library(${target} MODULE ${ARG_SOURCES} ${ARG_UNPARSED_ARGUMENTS})
  target_include_directories(${target} PRIVATE ${PROJECT_SOURCE_DIR}/engine/include)
  target_link_libraries(${target} PRIVATE nlohmann_json::nlohmann_json interfero_warnings)
  set_target_properties(${target} PROPERTIES
    PREFIX "lib"
    OUTPUT_NAME "ifo-mode-${name}"
    LIBRARY_OUTPUT_DIRECTORY ${INTERFERO_MODE_DIR}
    CXX_VISIBILITY_PRESET hidden
    VISIBILITY_INLINES_HIDDEN ON)
  target_link_options(${target} PRIVATE -Wl,--no-undefined)
  set_property(GLOBAL APPEND PROPERTY INTERFERO_MODES ${target})
endfunction()
