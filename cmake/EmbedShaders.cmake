# cmake -DOUT=header -DNAMESPACE=ns -DFILES="a.comp;b.comp" -P EmbedShaders.cmake
# Writes each shader file as `inline constexpr const char* k_<stem> = R"...";` so a mode's .so
# carries its own GLSL (compiled by the host at run time, errors naming the file and line).
set(content "// Generated from the mode's shaders/ folder; do not edit.\n#pragma once\nnamespace ${NAMESPACE} {\n")
foreach(f ${FILES})
  file(READ ${f} text)
  get_filename_component(stem ${f} NAME_WE)
  get_filename_component(name ${f} NAME)
  string(MAKE_C_IDENTIFIER ${stem} id)
  string(APPEND content "inline constexpr const char* k_${id} = R\"ifo_glsl(${text})ifo_glsl\";\n")
  string(APPEND content "inline constexpr const char* k_${id}_name = \"${name}\";\n")
endforeach()
string(APPEND content "}\n")
file(WRITE ${OUT}.tmp "${content}")
execute_process(COMMAND ${CMAKE_COMMAND} -E copy_if_different ${OUT}.tmp ${OUT})
