# clps-bench: one executable, one subcommand per bench/*.cpp that registers itself (see harness.hpp).
file(GLOB CLPS_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(clps-bench ${CLPS_BENCH_SOURCES})
target_link_libraries(clps-bench PRIVATE clps CLI11::CLI11)
set_target_properties(clps-bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
target_include_directories(clps-bench PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
install(TARGETS clps-bench RUNTIME DESTINATION bin)
if(TARGET clps_mpi)  # bench/mpi: subcommands that need MPI
  target_sources(clps-bench PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/mpi/data_parallel.cpp)
  target_link_libraries(clps-bench PRIVATE clps_mpi)
endif()
