find_package(benchmark QUIET)
if(benchmark_FOUND)
  add_executable(solver_bench solver_bench.cc)
  target_link_libraries(solver_bench PRIVATE calib_analysis benchmark::benchmark)
  target_compile_options(solver_bench PRIVATE ${CALIB_WARNINGS})
  target_compile_definitions(solver_bench PRIVATE CALIB_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
else()
  message(STATUS "Google Benchmark not found: bench/ is not built")
endif()

# A study: a plain executable of one source file (name.cc) that prints tables,
# on the analyses and the seeds' protocols.
function(calib_study name)
  add_executable(${name} ${name}.cc)
  target_link_libraries(${name} PRIVATE calib_analysis calib_seeds gflags)
  target_compile_options(${name} PRIVATE ${CALIB_WARNINGS})
endfunction()

# Accuracy studies.
calib_study(cramer_rao)
calib_study(pose_selection_bench)
calib_study(jacobian_bench)

# The speed suite of issue 9 (bench/suite/main.cc): every figure in one run.
add_library(calib_bench_suite STATIC suite/floor.cc suite/peer.cc suite/process.cc suite/scaling.cc)
target_link_libraries(calib_bench_suite PUBLIC calib_analysis)
target_include_directories(calib_bench_suite PUBLIC ${CMAKE_SOURCE_DIR})
target_compile_options(calib_bench_suite PRIVATE ${CALIB_WARNINGS})
target_link_libraries(jacobian_bench PRIVATE calib_bench_suite)
add_executable(bench_suite suite/main.cc)
target_link_libraries(bench_suite PRIVATE calib_bench_suite calib_report calib_seeds gflags)
target_compile_options(bench_suite PRIVATE ${CALIB_WARNINGS})
target_compile_definitions(bench_suite PRIVATE CALIB_SOURCE_DIR="${CMAKE_SOURCE_DIR}" CALIB_BINARY="$<TARGET_FILE:calib>")
add_dependencies(bench_suite calib)

# Optional: the seed's solver (IPOPT, Debian's coinor-libipopt-dev) on the same problem.
find_package(PkgConfig QUIET)
if(PkgConfig_FOUND)
  pkg_check_modules(IPOPT QUIET IMPORTED_TARGET ipopt)
endif()
if(IPOPT_FOUND)
  calib_study(ipopt_peer)
  target_link_libraries(ipopt_peer PRIVATE PkgConfig::IPOPT)
  target_compile_definitions(bench_suite PRIVATE CALIB_IPOPT_PEER="$<TARGET_FILE:ipopt_peer>")
  add_dependencies(bench_suite ipopt_peer)
else()
  message(STATUS "IPOPT not found (coinor-libipopt-dev): bench/ipopt_peer is not built")
endif()

# Open loop against closed loop on one simulated iCub (issue 10).
calib_study(closed_loop_study)
target_compile_definitions(closed_loop_study PRIVATE CALIB_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
