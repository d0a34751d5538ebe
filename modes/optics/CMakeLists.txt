# The scene's shared optics for the built-in modes (not a plugin): the DVR colour, OPD and dOPD
# channels every interference mode asks for in the same form (so the host computes each once), the
# interference parameters and passes (include/interfero/modes/), their shaders, and the CPU form of
# the interference pass that the tests and the sweep compare against (include/interfero/optics/).
set(gen_dir ${CMAKE_CURRENT_BINARY_DIR}/generated)
set(embedded ${CMAKE_CURRENT_SOURCE_DIR}/shaders/dvr_color.glsl)
add_custom_command(OUTPUT ${gen_dir}/optics_shaders.hpp
  COMMAND ${CMAKE_COMMAND} -DOUT=${gen_dir}/optics_shaders.hpp -DNAMESPACE=optics_shaders "-DFILES=${embedded}"
          -P ${CMAKE_SOURCE_DIR}/cmake/EmbedShaders.cmake
  DEPENDS ${embedded} ${CMAKE_SOURCE_DIR}/cmake/EmbedShaders.cmake
  COMMENT "embedding the scene channels' hooks")
add_library(interfero_mode_optics STATIC src/scene_channels.cpp src/interference_cpu.cpp src/white_light.cpp ${gen_dir}/optics_shaders.hpp)
target_include_directories(interfero_mode_optics PUBLIC include PRIVATE ${gen_dir})
target_link_libraries(interfero_mode_optics PUBLIC interfero_mode_sdk PRIVATE interfero_warnings)
target_compile_features(interfero_mode_optics PUBLIC cxx_std_20)
set_target_properties(interfero_mode_optics PROPERTIES POSITION_INDEPENDENT_CODE ON CXX_VISIBILITY_PRESET hidden
                                                     VISIBILITY_INLINES_HIDDEN ON)

# The shared passes' GLSL goes into the host's shader folder beside the engine's.
file(GLOB _optics_glsl CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/shaders/*.glsl)
set(_copied)
foreach(s ${_optics_glsl})
  get_filename_component(n ${s} NAME)
  if(n STREQUAL "dvr_color.glsl")
    continue()
  endif()
  add_custom_command(OUTPUT ${INTERFERO_SHADER_DIR}/${n}
    COMMAND ${CMAKE_COMMAND} -E copy_if_different ${s} ${INTERFERO_SHADER_DIR}/${n}
    DEPENDS ${s} COMMENT "shader ${n}")
  list(APPEND _copied ${INTERFERO_SHADER_DIR}/${n})
endforeach()
add_custom_target(interfero_mode_optics_shaders ALL DEPENDS ${_copied})
add_dependencies(interfero_mode_optics interfero_mode_optics_shaders)

if(INTERFERO_TESTS)
  interfero_plugin_tests(optics SOURCES tests/test_white_light.cpp)
endif()
