# GoogleTest suite of the C++ core. One executable per public header, plus the reader of
# the checked values file they share.
find_package(GTest REQUIRED)
include(GoogleTest)

# tests/data/checked_values.toml: the values the tests compare against, read at run time.
get_filename_component(AUVTRACK_CHECKED_VALUES_FILE
                       "${CMAKE_CURRENT_SOURCE_DIR}/../data/checked_values.toml" ABSOLUTE)
add_library(auvtrack_test_support STATIC checked_values.cpp)
target_include_directories(auvtrack_test_support PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}")
target_compile_definitions(auvtrack_test_support
                           PRIVATE AUVTRACK_CHECKED_VALUES="${AUVTRACK_CHECKED_VALUES_FILE}")
target_compile_options(auvtrack_test_support PRIVATE -Wall -Wextra)

set(AUVTRACK_CPP_TESTS
  test_checked_values
  test_integrator
  test_vehicle
  test_path
  test_waypoint_path
  test_reference
  test_controller
  test_simulator
  test_steppers
  test_bad_input
  test_scenario
  test_current
  test_current_physics
  test_metrics
  test_los
  test_adaptive
  test_batch
)

# Per-test limit: the unoptimized sanitizer build runs the solver-heavy tests (an
# integration grinding into an infeasible reference: 2-3 s in Release) 15-20x slower, up
# to a minute on two busy cores.
if(AUVTRACK_SANITIZE)
  set(AUVTRACK_TEST_TIMEOUT 360)
else()
  set(AUVTRACK_TEST_TIMEOUT 120)
endif()

foreach(name IN LISTS AUVTRACK_CPP_TESTS)
  add_executable(${name} ${name}.cpp)
  target_include_directories(${name} PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}")
  target_link_libraries(${name} PRIVATE auvtrack_test_support auvtrack::auvtrack
                                        GTest::gtest_main)
  target_compile_options(${name} PRIVATE -Wall -Wextra)
  if(AUVTRACK_SANITIZE)
    # Lets the brute-force reference searches take fewer samples under the unoptimized
    # sanitizer build (same code paths, fewer repetitions): kSanitizedBuild in test_helpers.
    target_compile_definitions(${name} PRIVATE AUVTRACK_TEST_SANITIZED=1)
  endif()
  # Discover at test time (not at build time), so a sanitizer build whose executables
  # need their runtime environment still registers every test.
  gtest_discover_tests(${name} DISCOVERY_MODE PRE_TEST DISCOVERY_TIMEOUT 60
                       PROPERTIES TIMEOUT ${AUVTRACK_TEST_TIMEOUT})
endforeach()

# The kernel self-check compares the Integrator's private numerics with SUNDIALS' own
# implementations: it needs the private headers of cpp/src and SUNDIALS, and is linked
# into this test only (never into the library).
target_sources(test_integrator PRIVATE kernel_check.cpp)
target_include_directories(test_integrator PRIVATE "${PROJECT_SOURCE_DIR}/cpp/src")
target_link_libraries(test_integrator PRIVATE auvtrack_sundials)
