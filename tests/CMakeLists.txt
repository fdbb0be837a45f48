find_package(GTest REQUIRED)
include(GoogleTest)

# calib_test(name [SLOW]): every test is labelled "fast" (under a minute) or,
# with SLOW, "slow" (minutes of work on two cores); both are in the whole
# suite, `ctest -L fast` runs the first alone.
function(calib_test name)
  add_executable(${name} ${name}.cc)
  target_link_libraries(${name} PRIVATE calib_report calib_seeds GTest::gtest_main)
  target_compile_options(${name} PRIVATE ${CALIB_WARNINGS})
  target_include_directories(${name} PRIVATE ${CMAKE_SOURCE_DIR})
  target_compile_definitions(${name} PRIVATE
    CALIB_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
    CALIB_SHARED_DIR="${CALIB_SHARED_DIR}"
    CALIB_BINARY="${CMAKE_BINARY_DIR}/bin/calib")
  if("SLOW" IN_LIST ARGN)
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS slow TIMEOUT 3000)
  else()
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS fast)
  endif()
endfunction()

# Every tests/*_test.cc is a test program (a new kind's test needs no line
# here); the slow ones are named.
set(CALIB_SLOW_TESTS honesty_test)
file(GLOB CALIB_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cc)
foreach(source ${CALIB_TEST_SOURCES})
  get_filename_component(name ${source} NAME_WE)
  if(name IN_LIST CALIB_SLOW_TESTS)
    calib_test(${name} SLOW)
  else()
    calib_test(${name})
  endif()
endforeach()

# The hand-eye peer: OpenCV's calibrateHandEye and solvePnP (Debian's
# libopencv-dev) on the same detections as the engine's pixel kind.
find_package(OpenCV REQUIRED COMPONENTS core calib3d)
target_include_directories(hand_eye_peer_test SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
target_link_libraries(hand_eye_peer_test PRIVATE opencv_core opencv_calib3d)

# The dependency direction of the includes (models <- problems <- datasets <-
# engine <- analysis <- report, seeds <- cli), and a negative control.
find_package(Python3 COMPONENTS Interpreter REQUIRED)
string(REPLACE ";" "," CALIB_KIND_USES_ARG "${CALIB_KIND_USES}")
add_test(NAME Layering.IncludesFollowTheDependencyDirection
         COMMAND ${Python3_EXECUTABLE} ${CMAKE_SOURCE_DIR}/tests/check_layering.py ${CMAKE_SOURCE_DIR}
                 --kind-uses=${CALIB_KIND_USES_ARG})
# Each rule once: a model including the engine, a kind another kind, a shared
# simulator a kind, the engine a kind.
add_test(NAME Layering.TheCheckFindsEveryViolation
         COMMAND ${Python3_EXECUTABLE} ${CMAKE_SOURCE_DIR}/tests/check_layering.py
                 ${CMAKE_SOURCE_DIR}/tests/data/layering_bad --expect-violations 4)
set_tests_properties(Layering.IncludesFollowTheDependencyDirection Layering.TheCheckFindsEveryViolation PROPERTIES LABELS fast)
# README.md's headline table and the seed-1 figures the guide states are
# those of the example jobs as shipped.
add_test(NAME Readme.FiguresAreThoseOfTheJobsAsShipped
         COMMAND ${Python3_EXECUTABLE} ${CMAKE_SOURCE_DIR}/scripts/readme_figures.py
                 --calib ${CMAKE_BINARY_DIR}/bin/calib --check ${CMAKE_SOURCE_DIR}/README.md
                 ${CMAKE_SOURCE_DIR}/docs/reproductions.md ${CMAKE_SOURCE_DIR}/docs/analysis.md)
set_tests_properties(Readme.FiguresAreThoseOfTheJobsAsShipped PROPERTIES LABELS fast)
# README.md's five-minute walkthrough, run as written in a fresh folder.
add_test(NAME Readme.WalkthroughRunsAsWritten
         COMMAND ${Python3_EXECUTABLE} ${CMAKE_SOURCE_DIR}/tests/readme_walkthrough.py
                 ${CMAKE_SOURCE_DIR} ${CMAKE_BINARY_DIR}/bin/calib)
set_tests_properties(Readme.WalkthroughRunsAsWritten PROPERTIES LABELS fast)

# The user guide (docs/, mkdocs.yml) builds without a warning (a link to a
# missing page is one) and every relative link of README.md and the guide
# leads to a file and heading that exist; a negative control for the latter.
add_test(NAME Docs.LinksResolve
         COMMAND ${Python3_EXECUTABLE} ${CMAKE_SOURCE_DIR}/scripts/check_links.py
                 ${CMAKE_SOURCE_DIR}/README.md ${CMAKE_SOURCE_DIR}/docs)
add_test(NAME Docs.TheLinkCheckFindsEveryBrokenLink
         COMMAND ${Python3_EXECUTABLE} ${CMAKE_SOURCE_DIR}/scripts/check_links.py
                 ${CMAKE_SOURCE_DIR}/tests/data/docs_bad/README.md ${CMAKE_SOURCE_DIR}/tests/data/docs_bad/docs
                 --expect-broken 4)
find_program(CALIB_MKDOCS mkdocs)
if(CALIB_MKDOCS)
  add_test(NAME Docs.SiteBuildsWithoutBrokenLinks
           COMMAND ${CALIB_MKDOCS} build --strict --quiet --config-file ${CMAKE_SOURCE_DIR}/mkdocs.yml
                   --site-dir ${CMAKE_BINARY_DIR}/site-test)
else()
  add_test(NAME Docs.SiteBuildsWithoutBrokenLinks
           COMMAND ${CMAKE_COMMAND} -E echo "mkdocs not found (scripts/install-deps.sh installs it): not built")
  set_tests_properties(Docs.SiteBuildsWithoutBrokenLinks PROPERTIES SKIP_REGULAR_EXPRESSION "not built")
endif()
set_tests_properties(Docs.LinksResolve Docs.TheLinkCheckFindsEveryBrokenLink Docs.SiteBuildsWithoutBrokenLinks
                     PROPERTIES LABELS fast)

# find_package(calib) from an installed tree, as a user's project does (not
# in a sanitizer build: its libraries need the sanitizer's flags downstream too).
if(NOT CALIB_SANITIZE)
  add_test(NAME Install.DownstreamProjectFindsAndUsesTheLibraries
           COMMAND ${CMAKE_COMMAND} -DBUILD=${CMAKE_BINARY_DIR} -DSOURCE=${CMAKE_SOURCE_DIR}
                   -DWORK=${CMAKE_BINARY_DIR}/downstream -P ${CMAKE_SOURCE_DIR}/tests/downstream/run.cmake)
  set_tests_properties(Install.DownstreamProjectFindsAndUsesTheLibraries PROPERTIES LABELS fast)
endif()

# The bench suite's quick mode (bench/suite): correctness of what it compares.
target_compile_definitions(bench_suite_test PRIVATE CALIB_BENCH_SUITE="$<TARGET_FILE:bench_suite>")
add_dependencies(bench_suite_test bench_suite)
