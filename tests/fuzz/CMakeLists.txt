# libFuzzer targets for the loaders (job, robot model, datasets of every kind),
# built only in a clang build with -DCALIB_FUZZ=ON (see tests/fuzz/run_fuzzers.sh).
foreach(target fuzz_job fuzz_robot fuzz_dataset fuzz_urdf fuzz_options)
  add_executable(${target} ${target}.cc)
  target_link_libraries(${target} PRIVATE calib_engine)
  target_include_directories(${target} PRIVATE ${CMAKE_SOURCE_DIR})
  target_compile_definitions(${target} PRIVATE CALIB_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
  target_compile_options(${target} PRIVATE ${CALIB_WARNINGS} -fsanitize=fuzzer)
  target_link_options(${target} PRIVATE -fsanitize=fuzzer)
endforeach()
# The plan's options are read by the analysis layer.
target_link_libraries(fuzz_options PRIVATE calib_analysis)
