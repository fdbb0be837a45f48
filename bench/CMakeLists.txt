find_package(benchmark QUIET)
if(benchmark_FOUND)
  add_executable(solver_bench solver_bench.cc)
  target_link_libraries(solver_bench PRIVATE calib_core benchmark::benchmark)
  target_compile_definitions(solver_bench PRIVATE CALIB_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
else()
  message(STATUS "Google Benchmark not found: bench/ is not built")
endif()

# Accuracy studies: plain executables that print tables.
add_executable(cramer_rao cramer_rao.cc)
target_link_libraries(cramer_rao PRIVATE calib_core gflags)
add_executable(pose_selection_bench pose_selection_bench.cc)
target_link_libraries(pose_selection_bench PRIVATE calib_core gflags)
