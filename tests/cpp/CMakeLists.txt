# GoogleTest suite of the C++ core (issue 2). One executable per public header.
find_package(GTest REQUIRED)
include(GoogleTest)

set(AUVTRACK_CPP_TESTS
  test_ode
  test_vehicle
  test_path
  test_reference
  test_controller
  test_simulator
  test_steppers
  test_bad_input
)

foreach(name IN LISTS AUVTRACK_CPP_TESTS)
  add_executable(${name} ${name}.cpp)
  target_include_directories(${name} PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}")
  target_link_libraries(${name} PRIVATE auvtrack::auvtrack GTest::gtest_main)
  target_compile_options(${name} PRIVATE -Wall -Wextra)
  # Discover at test time (not at build time), so a sanitizer build whose executables
  # need their runtime environment still registers every test.
  gtest_discover_tests(${name} DISCOVERY_MODE PRE_TEST DISCOVERY_TIMEOUT 60
                       PROPERTIES TIMEOUT 120)
endforeach()
