# The engine, as three libraries with one-way dependencies (OVERVIEW.md):
#   interfero_mode_sdk   the plugin SDK (header only): the C ABI and its C++ helper, its own include
#                        root (sdk/include), so that a mode's include path holds nothing else;
#   interfero_core       errors, paths and the scene's data (volume, camera, transfer function, index
#                        map, slicer, bricks, the pyramid's levels): no Vulkan, no glslang; io/ and
#                        the fuzzers link only this;
#   interfero_engine     the GPU layer, the frame graph, the plugin loader and the renderer;
# the CPU references the tests and `bench --sweep` hold the engine to are reference/'s, and the
# application (the scene file, phantoms, the medium's estimate, framing) is app/'s: the engine links
# neither.
add_library(interfero_mode_sdk INTERFACE)
target_include_directories(interfero_mode_sdk INTERFACE $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/sdk/include>
                           $<INSTALL_INTERFACE:include/interfero-mode-sdk>)
target_link_libraries(interfero_mode_sdk INTERFACE nlohmann_json::nlohmann_json)
set_target_properties(interfero_mode_sdk PROPERTIES EXPORT_NAME mode_sdk)
add_library(Interfero::mode_sdk ALIAS interfero_mode_sdk)

add_library(interfero_core STATIC
  src/core/error.cpp
  src/core/paths.cpp
  src/core/mapped_file.cpp
  src/core/atomic_file.cpp
  src/core/collective.cpp
  src/scene/volume.cpp
  src/scene/texels.cpp
  src/scene/camera.cpp
  src/scene/transfer_function.cpp
  src/scene/index_map.cpp
  src/scene/slicer.cpp
  src/scene/brick_layout.cpp
  src/scene/pyramid.cpp)
target_include_directories(interfero_core PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
                           $<INSTALL_INTERFACE:include> PRIVATE src)
target_link_libraries(interfero_core PUBLIC glm::glm fmt::fmt spdlog::spdlog nlohmann_json::nlohmann_json
                      PRIVATE $<BUILD_INTERFACE:interfero_warnings>)
target_compile_definitions(interfero_core PUBLIC GLM_FORCE_XYZW_ONLY)
set_target_properties(interfero_core PROPERTIES EXPORT_NAME core)
add_library(Interfero::core ALIAS interfero_core)

add_library(interfero_engine STATIC
  src/gpu/context.cpp
  src/gpu/resources.cpp
  src/gpu/host_memory.cpp
  src/gpu/shader_compiler.cpp
  src/gpu/compute_pipeline.cpp
  src/gpu/commands.cpp
  src/gpu/swapchain.cpp
  src/graph/frame_graph.cpp
  src/plugin/mode_registry.cpp
  src/plugin/mode_schema.cpp
  src/render/volume_texture.cpp
  src/render/occupancy.cpp
  src/render/channel_program.cpp
  src/render/cast_plan.cpp
  src/render/plan_host.cpp
  src/render/renderer.cpp
  src/render/pipeline_cache.cpp
  src/render/passes/ray_cast.cpp
  src/render/passes/fill_outside.cpp
  src/render/passes/brick_sweep.cpp
  src/render/passes/mode_pass.cpp
  src/render/readback.cpp
  src/render/frame_limits.cpp
  src/render/passes/composite.cpp
  src/render/passes/display_range.cpp
  src/render/composite.cpp
  src/render/split_reduce.cpp
  src/render/split_cast.cpp)
target_include_directories(interfero_engine PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
                           $<INSTALL_INTERFACE:include> PRIVATE src)
target_link_libraries(interfero_engine
  PUBLIC interfero_core interfero_mode_sdk Vulkan::Vulkan
  PRIVATE glslang::glslang glslang::SPIRV glslang::glslang-default-resource-limits ${CMAKE_DL_LIBS} Threads::Threads
          $<BUILD_INTERFACE:interfero_warnings>)
# Installed (and aliased in the tree) as Interfero::engine.
set_target_properties(interfero_engine PROPERTIES EXPORT_NAME engine)
add_library(Interfero::engine ALIAS interfero_engine)


# UBSan's vptr check needs the typeinfo of the classes it sees used; Debian builds glslang without
# RTTI, so the one file that uses glslang's classes goes without that check.
if(INTERFERO_SANITIZE OR INTERFERO_FUZZ)
  set_source_files_properties(src/gpu/shader_compiler.cpp PROPERTIES COMPILE_OPTIONS -fno-sanitize=vptr)
endif()

# Shaders are compiled at run time (so a mode writer's edit needs no rebuild, and errors carry the
# file and line); the build copies them next to the binary.
file(GLOB INTERFERO_ENGINE_SHADERS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/shaders/*)
set(_copied)
foreach(s ${INTERFERO_ENGINE_SHADERS})
  get_filename_component(n ${s} NAME)
  add_custom_command(OUTPUT ${INTERFERO_SHADER_DIR}/${n}
    COMMAND ${CMAKE_COMMAND} -E copy_if_different ${s} ${INTERFERO_SHADER_DIR}/${n}
    DEPENDS ${s} COMMENT "shader ${n}")
  list(APPEND _copied ${INTERFERO_SHADER_DIR}/${n})
endforeach()
add_custom_target(interfero_shaders ALL DEPENDS ${_copied})
add_dependencies(interfero_engine interfero_shaders)
