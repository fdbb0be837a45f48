cmake_minimum_required(VERSION 3.25)
project(kinematic_calibration VERSION 0.6.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

# Sanitizer variant: -DCALIB_SANITIZE=address,undefined (use a separate build
# folder). Debian's libceres is built without sanitizers and with Eigen's
# default alignment assumption: glibc's malloc is 16-byte aligned, so Eigen
# uses plain malloc/free for its heap arrays (EIGEN_MALLOC_ALREADY_ALIGNED).
# Eigen turns that assumption off when __SANITIZE_ADDRESS__ is defined, which
# would make our objects free Ceres' Eigen arrays with its hand-made aligned
# free (and the reverse). Keeping the define at 1 keeps both sides on one
# allocator; the sanitizer variant is built without NDEBUG, so Eigen's assert
# checks that every such block is really 16-byte aligned. The normal build
# uses Eigen exactly as Ceres does (same headers, default alignment and
# vectorisation flags: no -march, no EIGEN_* overrides).
# Eigen's heap layout and alignment must be the same in our code and in
# libceres (Debian's, built for generic x86-64 with Eigen's defaults): an
# -march/-mavx or an EIGEN_* define in the flags would change it on one side
# only, so they are refused rather than left to corrupt memory at run time.
foreach(flags_var CMAKE_CXX_FLAGS CMAKE_CXX_FLAGS_${CMAKE_BUILD_TYPE})
  string(TOUPPER "${flags_var}" flags_var)
  if("${${flags_var}}" MATCHES "(-march=|-mavx|-mfma|EIGEN_)")
    message(FATAL_ERROR "${flags_var} has '${CMAKE_MATCH_1}': Eigen would be laid out differently from libceres' "
                        "(see the comment above CALIB_SANITIZE in CMakeLists.txt)")
  endif()
endforeach()

set(CALIB_SANITIZE "" CACHE STRING "Sanitizers to build with, e.g. address,undefined (empty: none)")
# Off only to see the mismatch for oneself (the free errors of issue 11).
option(CALIB_SANITIZE_EIGEN_LIKE_CERES "With CALIB_SANITIZE: keep Eigen's heap allocation as in libceres" ON)
if(CALIB_SANITIZE)
  add_compile_options(-fsanitize=${CALIB_SANITIZE} -fno-omit-frame-pointer -fno-sanitize-recover=all -O1 -g -UNDEBUG)
  if(CALIB_SANITIZE_EIGEN_LIKE_CERES)
    add_compile_definitions(EIGEN_MALLOC_ALREADY_ALIGNED=1)
  endif()
  add_link_options(-fsanitize=${CALIB_SANITIZE})
endif()

# Fuzzing variant: -DCALIB_FUZZ=ON with clang (-DCMAKE_CXX_COMPILER=clang++),
# usually together with CALIB_SANITIZE=address,undefined: every library is
# instrumented for libFuzzer's coverage and tests/fuzz builds the targets
# (tests/fuzz/run_fuzzers.sh does all of it).
option(CALIB_FUZZ "Build the libFuzzer targets of tests/fuzz (clang only)" OFF)
if(CALIB_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "CALIB_FUZZ needs clang (libFuzzer): -DCMAKE_CXX_COMPILER=clang++")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()

find_package(Ceres 2.1 REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(nlohmann_json 3 REQUIRED)
find_package(gflags REQUIRED)
# URDF robot models (datasets/io/urdf_io.h): Debian's liburdfdom-dev.
find_package(urdfdom REQUIRED)

# Where the shared reference data (../shared/external) lives; tests that use it
# are skipped with a message when it is absent.
set(CALIB_SHARED_DIR "${CMAKE_SOURCE_DIR}/../shared" CACHE PATH "Shared reference folder")

# The version recorded in every output's marker file.
file(WRITE ${CMAKE_BINARY_DIR}/generated/calib_version.h.tmp
     "#pragma once\n#define CALIB_VERSION \"${PROJECT_VERSION}\"\n")
configure_file(${CMAKE_BINARY_DIR}/generated/calib_version.h.tmp ${CMAKE_BINARY_DIR}/generated/calib_version.h COPYONLY)

# One library per layer; each lists only the layer below it, so that an
# include against the direction fails to link (and tests/layering_test checks
# the includes themselves):
#   models <- problems <- datasets <- engine <- analysis <- report, seeds <- cli
set(CALIB_WARNINGS -Wall -Wextra -Wshadow)

# A static library needs no other library to be built first: without this,
# make compiles the layers one after another and one core idles at the end
# of each.
set(CMAKE_OPTIMIZE_DEPENDENCIES ON)

add_library(calib_models STATIC
  models/base/eigen_decompositions.cc
  models/base/interrupt.cc
  models/base/plausible.cc
  models/base/reporter.cc
  models/camera_model.cc
  models/dh_conversion.cc
  models/robot_model.cc
  models/kinematic_path.cc
  models/stereo_camera.cc)
# The models are templated on the scalar (double and ceres::Jet, ceres/rotation.h):
# they link what they include.
target_link_libraries(calib_models PUBLIC Eigen3::Eigen Ceres::ceres)
# Nothing but explicit instantiations, and the longest file to compile: on its
# own it compiles beside a batch instead of lengthening one.
set_source_files_properties(models/base/eigen_decompositions.cc PROPERTIES SKIP_UNITY_BUILD_INCLUSION ON)

# Measurement kinds live in folders of their own (problems/<kind>/ and
# datasets/<kind>/); they are picked up by these globs, so that adding a kind
# touches no list here.
file(GLOB CALIB_KIND_PROBLEMS CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/problems/*/*.cc)
add_library(calib_problems STATIC
  problems/losses.cc
  problems/path_jacobian.cc
  problems/noise_model.cc
  problems/parameter_layout.cc
  problems/problem_builder.cc
  problems/rotation_manifold.cc
  ${CALIB_KIND_PROBLEMS})
target_link_libraries(calib_problems PUBLIC calib_models)

# Dataset kinds register their loaders from static initialisers in their own
# files (a new kind touches no central list). A static library drops object
# files nothing refers to, and with them the registration, so every consumer
# links this library whole (LINK_LIBRARY:WHOLE_ARCHIVE, passed on through
# calib_engine's public link).
# Where one kind builds on another (USER:USED), stated here and checked by
# tests/check_layering.py: the closed-loop simulator holds its contacts with
# the self-touch solver on the skin.
set(CALIB_KIND_USES "closed_loop:skin_touch")
file(GLOB CALIB_KIND_DATASETS CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/datasets/*/*.cc)
list(FILTER CALIB_KIND_DATASETS EXCLUDE REGEX "/datasets/(io|data)/")
add_library(calib_datasets STATIC
  datasets/dataset.cc
  datasets/scenario.cc
  datasets/io/input_files.cc
  datasets/io/output_folder.cc
  datasets/io/json_reader.cc
  datasets/io/csv.cc
  datasets/io/robot_io.cc
  datasets/io/sample_io.cc
  datasets/io/urdf_io.cc
  ${CALIB_KIND_DATASETS})
target_link_libraries(calib_datasets PUBLIC calib_problems nlohmann_json::nlohmann_json urdfdom::urdfdom_model)

add_library(calib_engine STATIC
  calib/engine/analysis_options.cc
  calib/engine/assembly.cc
  calib/engine/bench_settings.cc
  calib/engine/calibration_problem.cc
  calib/engine/job.cc
  calib/engine/job_blocks.cc
  calib/engine/metrics.cc
  calib/engine/parallel_evaluation.cc
  calib/engine/concurrent.cc
  calib/engine/parameters.cc
  calib/engine/solve.cc
  calib/engine/solver_options.cc)
target_link_libraries(calib_engine PUBLIC "$<BUILD_INTERFACE:$<LINK_LIBRARY:WHOLE_ARCHIVE,calib_datasets>>"
                                           "$<INSTALL_INTERFACE:$<LINK_LIBRARY:WHOLE_ARCHIVE,calib::datasets>>")

add_library(calib_analysis STATIC
  calib/analysis/analysis.cc
  calib/analysis/compensation.cc
  calib/analysis/findings.cc
  calib/analysis/frame_accuracy.cc
  calib/analysis/leverage.cc
  calib/analysis/monte_carlo.cc
  calib/analysis/bias_correction.cc
  calib/analysis/simulator_draws.cc
  calib/analysis/region_bias.cc
  calib/analysis/plan.cc
  calib/analysis/plausibility.cc
  calib/analysis/pose_selection.cc
  calib/analysis/settings_bench.cc
  calib/analysis/validation.cc)
target_link_libraries(calib_analysis PUBLIC calib_engine)

add_library(calib_report STATIC
  calib/report/bench_report.cc
  calib/report/montecarlo_report.cc
  calib/report/plan_report.cc
  calib/report/report.cc
  calib/report/svg.cc
  calib/report/output.cc
  calib/report/pictures.cc
  calib/report/result_json.cc
  calib/report/run_report.cc)
target_link_libraries(calib_report PUBLIC calib_analysis)

add_library(calib_seeds STATIC
  calib/seeds/seed_tables.cc
  calib/seeds/hand_eye_evaluation.cc
  calib/seeds/knn_map.cc
  calib/seeds/correction.cc)
target_link_libraries(calib_seeds PUBLIC calib_engine)

set(CALIB_LIBRARIES calib_models calib_problems calib_datasets calib_engine calib_analysis calib_report calib_seeds)
# Unity build: each library's sources are compiled a few at a time as one
# translation unit, so the heavy headers (Eigen, Ceres, nlohmann-json) are
# parsed, and their templates instantiated and optimised, once per batch
# instead of once per file; a build from scratch of `calib` takes about a
# third less time. Off suits editing (a change recompiles one file, not its
# batch); .ci/run builds its sanitizer variant with it off, so every file still
# compiles on its own. Names in a file's anonymous namespace must therefore be
# unique within its library.
option(CALIB_UNITY_BUILD "Compile each library's sources in batches (faster from scratch)" ON)
foreach(lib ${CALIB_LIBRARIES})
  target_include_directories(${lib} PUBLIC $<BUILD_INTERFACE:${CMAKE_SOURCE_DIR}>
                                           $<BUILD_INTERFACE:${CMAKE_BINARY_DIR}/generated>
                                           $<INSTALL_INTERFACE:include/calib>)
  target_compile_options(${lib} PRIVATE ${CALIB_WARNINGS})
  string(REPLACE "calib_" "" export_name ${lib})
  set_target_properties(${lib} PROPERTIES EXPORT_NAME ${export_name})  # calib::engine, ...
  set_target_properties(${lib} PROPERTIES UNITY_BUILD ${CALIB_UNITY_BUILD} UNITY_BUILD_BATCH_SIZE 6)
endforeach()

file(GLOB CALIB_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/calib/cli/*.cc)
add_executable(calib ${CALIB_CLI_SOURCES})
target_link_libraries(calib PRIVATE calib_report calib_seeds gflags)
target_compile_options(calib PRIVATE ${CALIB_WARNINGS})
set_target_properties(calib PROPERTIES UNITY_BUILD ${CALIB_UNITY_BUILD} UNITY_BUILD_BATCH_SIZE 6)
# Where `calib simulate` finds its default robots (models/robots/*.json): the
# source tree of this build, then the installed share/calib.
include(GNUInstallDirs)
target_compile_definitions(calib PRIVATE CALIB_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
                                         CALIB_DATA_DIR="${CMAKE_INSTALL_FULL_DATADIR}/calib")

# Installed tree: the libraries (calib::models ... calib::seeds), their headers
# under include/calib/ (same paths as in the source tree), the CLI, and
# calibConfig.cmake for find_package(calib). tests/downstream builds against it.
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)
install(TARGETS ${CALIB_LIBRARIES} calib EXPORT calibTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
foreach(dir models problems datasets calib)
  # The CLI's own headers are not part of the library.
  install(DIRECTORY ${dir} DESTINATION include/calib FILES_MATCHING PATTERN "*.h" PATTERN "cli" EXCLUDE)
endforeach()
install(FILES ${CMAKE_BINARY_DIR}/generated/calib_version.h DESTINATION include/calib)
install(DIRECTORY models/robots DESTINATION ${CMAKE_INSTALL_DATADIR}/calib/models FILES_MATCHING PATTERN "*.json")
install(EXPORT calibTargets NAMESPACE calib:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/calib)
configure_package_config_file(cmake/calibConfig.cmake.in ${CMAKE_BINARY_DIR}/calibConfig.cmake
                              INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/calib)
write_basic_package_version_file(${CMAKE_BINARY_DIR}/calibConfigVersion.cmake COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_BINARY_DIR}/calibConfig.cmake ${CMAKE_BINARY_DIR}/calibConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/calib)

include(CTest)
if(CALIB_FUZZ)
  add_subdirectory(tests/fuzz)
else()
  if(BUILD_TESTING)
    add_subdirectory(tests)
  endif()
  add_subdirectory(bench)
endif()

# The user guide as a browsable site: `cmake --build build --target docs`
# writes build/site/ (open build/site/index.html); needs Debian's mkdocs.
find_program(CALIB_MKDOCS mkdocs)
if(CALIB_MKDOCS)
  add_custom_target(docs
                    COMMAND ${CALIB_MKDOCS} build --strict --config-file ${CMAKE_SOURCE_DIR}/mkdocs.yml
                            --site-dir ${CMAKE_BINARY_DIR}/site
                    COMMENT "Building the user guide into ${CMAKE_BINARY_DIR}/site")
endif()
