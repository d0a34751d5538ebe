# The CPU references (interfero_reference): the exact integrals along a ray that DVR and the
# interference modes are held to, and the compositor's per-pixel form. The tests and `bench --sweep`
# link them; the engine does not.
add_library(interfero_reference STATIC src/reference_dvr.cpp src/reference_opd.cpp src/composite_lenses.cpp)
target_include_directories(interfero_reference PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
                           $<INSTALL_INTERFACE:include>)
# (interfero_engine for the compositor's types; the references themselves use none of its GPU code)
target_link_libraries(interfero_reference PUBLIC interfero_core interfero_engine PRIVATE $<BUILD_INTERFACE:interfero_warnings>)
set_target_properties(interfero_reference PROPERTIES EXPORT_NAME reference)
add_library(Interfero::reference ALIAS interfero_reference)
