# interfero_add_mode(NAME SOURCES ... [SHADERS ...] [SHADER_NAMESPACE X]): builds a mode as the plugin
# libifo-mode-<NAME>.so. A mode sees only the engine's public headers (interfero/plugin/*), never
# links the engine, and is loaded by name from INTERFERO_PLUGIN_PATH or <binary>/modes.
# SHADERS are embedded into the library as strings in the generated header <NAME>_shaders.hpp
# (namespace <NAME>_shaders, one k_<stem> per file; SHADER_NAMESPACE X names them X_shaders instead,
# for a variant built from another mode's source); they may #include the engine's shared shader
# components (ifo_frame.glsl, interference.glsl, robust_range.glsl, ...), which the host resolves.
#
# In the tree these come from the source; in an installed SDK, from InterferoConfig.cmake:
#   INTERFERO_MODE_INCLUDE_DIR  the public headers
#   INTERFERO_MODE_DIR          where plugins are written (default: <build>/modes)
#   INTERFERO_EMBED_SCRIPT      EmbedShaders.cmake
if(NOT INTERFERO_EMBED_SCRIPT)
  set(INTERFERO_EMBED_SCRIPT ${CMAKE_CURRENT_LIST_DIR}/EmbedShaders.cmake)
endif()
if(NOT INTERFERO_MODE_DIR)
  set(INTERFERO_MODE_DIR ${CMAKE_BINARY_DIR}/modes)
endif()
function(interfero_add_mode name)
  cmake_parse_arguments(ARG "" "SHADER_NAMESPACE" "SOURCES;SHADERS" ${ARGN})
  set(target ifo-mode-${name})
  add_library(${target} MODULE ${ARG_SOURCES} ${ARG_UNPARSED_ARGUMENTS})
  if(ARG_SHADERS)
    set(gen_dir ${CMAKE_CURRENT_BINARY_DIR}/generated)
    if(ARG_SHADER_NAMESPACE)
      set(ns ${ARG_SHADER_NAMESPACE})
    else()
      string(MAKE_C_IDENTIFIER ${name} ns)
    endif()
    set(header ${gen_dir}/${ns}_shaders.hpp)
    set(abs_shaders)
    foreach(s ${ARG_SHADERS})
      get_filename_component(abs ${s} ABSOLUTE BASE_DIR ${CMAKE_CURRENT_SOURCE_DIR})
      list(APPEND abs_shaders ${abs})
    endforeach()
    string(REPLACE ";" "\\;" files_arg "${abs_shaders}")
    add_custom_command(OUTPUT ${header}
      COMMAND ${CMAKE_COMMAND} -DOUT=${header} -DNAMESPACE=${ns}_shaders "-DFILES=${files_arg}" -P ${INTERFERO_EMBED_SCRIPT}
      DEPENDS ${abs_shaders} ${INTERFERO_EMBED_SCRIPT}
      COMMENT "embedding ${name} shaders")
    target_sources(${target} PRIVATE ${header})
    target_include_directories(${target} PRIVATE ${gen_dir})
  endif()
  target_include_directories(${target} PRIVATE ${INTERFERO_MODE_INCLUDE_DIR})
  target_link_libraries(${target} PRIVATE nlohmann_json::nlohmann_json)
  if(TARGET interfero_warnings)
    target_link_libraries(${target} PRIVATE interfero_warnings)
  endif()
  target_compile_features(${target} PRIVATE cxx_std_20)
  set_target_properties(${target} PROPERTIES
    PREFIX "lib"
    OUTPUT_NAME "ifo-mode-${name}"
    LIBRARY_OUTPUT_DIRECTORY ${INTERFERO_MODE_DIR}
    CXX_VISIBILITY_PRESET hidden
    VISIBILITY_INLINES_HIDDEN ON)
  target_link_options(${target} PRIVATE -Wl,--no-undefined)
  set_property(GLOBAL APPEND PROPERTY INTERFERO_MODES ${target})
endfunction()
