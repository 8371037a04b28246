# The auvtrack C++ library.
configure_file(include/auvtrack/version.hpp.in
               "${CMAKE_CURRENT_BINARY_DIR}/generated/auvtrack/version.hpp" @ONLY)

add_library(auvtrack STATIC
  src/errors.cpp
  src/integrator.cpp
  src/vector_kernels.cpp
  src/dense_solver.cpp
  src/vehicle.cpp
  src/path.cpp
  src/waypoint_path.cpp
  src/reference.cpp
  src/controller.cpp
  src/los.cpp
  src/adaptive.cpp
  src/simulator.cpp
  src/scenario.cpp
  src/signals.cpp
  src/current.cpp
  src/metrics.cpp
  src/batch.cpp
)
add_library(auvtrack::auvtrack ALIAS auvtrack)
target_include_directories(auvtrack PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<BUILD_INTERFACE:${CMAKE_CURRENT_BINARY_DIR}/generated>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_compile_features(auvtrack PUBLIC cxx_std_17)
find_package(Threads REQUIRED)  # run_batch's worker threads
target_link_libraries(auvtrack PUBLIC Eigen3::Eigen Threads::Threads PRIVATE auvtrack_sundials)
# Static library: its users must link SUNDIALS too (exported as a link-only dependency).
target_link_libraries(auvtrack INTERFACE $<LINK_ONLY:auvtrack_sundials>)
target_compile_options(auvtrack PRIVATE -Wall -Wextra -Wpedantic)
set_target_properties(auvtrack PROPERTIES POSITION_INDEPENDENT_CODE ON
                                          CXX_VISIBILITY_PRESET hidden
                                          VISIBILITY_INLINES_HIDDEN ON)

if(AUVTRACK_INSTALL)
  include(GNUInstallDirs)
  include(CMakePackageConfigHelpers)
  install(TARGETS auvtrack auvtrack_sundials EXPORT auvtrackTargets
          ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
          INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
  install(DIRECTORY include/auvtrack DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}
          FILES_MATCHING PATTERN "*.hpp")
  install(FILES "${CMAKE_CURRENT_BINARY_DIR}/generated/auvtrack/version.hpp"
          DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/auvtrack)
  install(EXPORT auvtrackTargets NAMESPACE auvtrack::
          DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/auvtrack)
  configure_package_config_file("${PROJECT_SOURCE_DIR}/cmake/auvtrackConfig.cmake.in"
    "${CMAKE_CURRENT_BINARY_DIR}/auvtrackConfig.cmake"
    INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/auvtrack)
  write_basic_package_version_file("${CMAKE_CURRENT_BINARY_DIR}/auvtrackConfigVersion.cmake"
    COMPATIBILITY SameMinorVersion)
  install(FILES "${CMAKE_CURRENT_BINARY_DIR}/auvtrackConfig.cmake"
                "${CMAKE_CURRENT_BINARY_DIR}/auvtrackConfigVersion.cmake"
                "${PROJECT_SOURCE_DIR}/cmake/auvtrackSundialsStaticCore.cmake"
          DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/auvtrack)
endif()
