# The command line: render, view, bench, info, phantom, demo (the session and the viewer are ui/).
add_executable(interfero main.cpp commands.cpp sweep.cpp bench_readers.cpp bench_table.cpp bench_split.cpp bench_levels.cpp cache_command.cpp compare_command.cpp mpi_collective.cpp)
target_sources(interfero PRIVATE fault_signals.cpp)  # (SIGBUS on a truncated mapped file)
# A render split over processes runs under Open MPI's mpirun (Debian's libopenmpi-dev, openmpi-bin).
find_package(MPI REQUIRED COMPONENTS C)
target_link_libraries(interfero PRIVATE MPI::MPI_C)
target_compile_definitions(interfero PRIVATE INTERFERO_HAVE_MPI)
target_link_libraries(interfero PRIVATE interfero_viewer interfero_session interfero_reference interfero_mode_optics CLI11::CLI11
                      interfero_warnings)
# Modes are loaded at run time; building the tool builds them too.
get_property(_modes GLOBAL PROPERTY INTERFERO_MODES)
if(_modes)
  add_dependencies(interfero ${_modes})
endif()
