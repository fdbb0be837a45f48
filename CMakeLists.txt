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
set(CALIB_SANITIZE "" CACHE STRING "Sanitizers to build with, e.g. address,undefined (empty: none)")
if(CALIB_SANITIZE)
  add_compile_options(-fsanitize=${CALIB_SANITIZE} -fno-omit-frame-pointer -fno-sanitize-recover=all -O1 -g -UNDEBUG)
  add_compile_definitions(EIGEN_MALLOC_ALREADY_ALIGNED=1)
  add_link_options(-fsanitize=${CALIB_SANITIZE})
endif()

find_package(Ceres 2.1 REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(nlohmann_json 3 REQUIRED)
find_package(gflags REQUIRED)

# Where the shared reference data (../shared/external) lives; tests that use it
# are skipped with a message when it is absent.
set(CALIB_SHARED_DIR "${CMAKE_SOURCE_DIR}/../shared" CACHE PATH "Shared reference folder")

# The report's plotting script, embedded so that the binary needs no data files.
file(READ ${CMAKE_SOURCE_DIR}/calib/report/report_plots.py CALIB_PLOT_SCRIPT)
configure_file(calib/report/report_plots_script.h.in ${CMAKE_BINARY_DIR}/generated/calib/report_plots_script.h @ONLY)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS calib/report/report_plots.py)
# The version recorded in every output's marker file.
file(WRITE ${CMAKE_BINARY_DIR}/generated/calib_version.h.tmp
     "#pragma once\n#define CALIB_VERSION \"${PROJECT_VERSION}\"\n")
configure_file(${CMAKE_BINARY_DIR}/generated/calib_version.h.tmp ${CMAKE_BINARY_DIR}/generated/calib_version.h COPYONLY)

add_library(calib_core OBJECT
  models/base/interrupt.cc
  models/robot_model.cc
  models/kinematic_path.cc
  models/stereo_camera.cc
  problems/problem_builder.cc
  problems/point/point_path_builder.cc
  problems/skin_touch/skin_touch_builder.cc
  problems/position/position_builder.cc
  problems/camera_arm/camera_arm_builder.cc
  problems/losses.cc
  datasets/io/input_files.cc
  datasets/io/output_folder.cc
  datasets/io/csv.cc
  datasets/io/sample_io.cc
  datasets/skin_touch/skin_touch_dataset.cc
  datasets/position/position_dataset.cc
  datasets/camera_arm/camera_arm_dataset.cc
  datasets/simulators/self_touch_simulator.cc
  datasets/simulators/inverse_kinematics.cc
  datasets/simulators/joint_errors.cc
  datasets/simulators/hand_eye_simulator.cc
  datasets/io/json_reader.cc
  datasets/io/robot_io.cc
  calib/engine/parameters.cc
  calib/engine/job.cc
  calib/engine/solve.cc
  calib/analysis/analysis.cc
  calib/analysis/monte_carlo.cc
  calib/analysis/pose_selection.cc
  calib/seeds/knn_map.cc
  calib/seeds/hand_eye_evaluation.cc
  calib/seeds/correction.cc
  calib/engine/metrics.cc
  calib/report/output.cc
  calib/report/report.cc
  calib/seeds/seed_tables.cc
)
target_include_directories(calib_core PUBLIC ${CMAKE_SOURCE_DIR} ${CMAKE_BINARY_DIR}/generated)
target_link_libraries(calib_core PUBLIC Ceres::ceres Eigen3::Eigen nlohmann_json::nlohmann_json)
target_compile_options(calib_core PRIVATE -Wall -Wextra)

add_executable(calib calib/cli/main.cc)
target_link_libraries(calib PRIVATE calib_core gflags)

include(CTest)
if(BUILD_TESTING)
  add_subdirectory(tests)
endif()
add_subdirectory(bench)
