cmake_minimum_required(VERSION 3.18)

# The version lives in pyproject.toml only: read it from there (under scikit-build-core,
# which reads the same file, SKBUILD_PROJECT_VERSION must agree).
file(STRINGS "${CMAKE_CURRENT_SOURCE_DIR}/pyproject.toml" _auv_version_line
     REGEX "^version *= *\"[0-9]+\\.[0-9]+\\.[0-9]+\"")
if(NOT _auv_version_line MATCHES "\"([0-9]+\\.[0-9]+\\.[0-9]+)\"")
  message(FATAL_ERROR "auvtrack: no version = \"X.Y.Z\" line in pyproject.toml")
endif()
set(_auv_version "${CMAKE_MATCH_1}")
if(DEFINED SKBUILD_PROJECT_VERSION AND NOT SKBUILD_PROJECT_VERSION VERSION_EQUAL _auv_version)
  message(FATAL_ERROR "auvtrack: pyproject.toml says ${_auv_version}, scikit-build-core "
                      "${SKBUILD_PROJECT_VERSION}")
endif()

# C is enabled because SUNDIALS 7 built with MPI calls find_dependency(MPI) for C.
project(auvtrack VERSION ${_auv_version} LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(AUVTRACK_BUILD_TESTS "Build the GoogleTest suite" ON)
option(AUVTRACK_BUILD_PYTHON "Build the pybind11 module (set by scikit-build-core)" OFF)
option(AUVTRACK_BUILD_FMUS "Build the FMI 2.0 and 3.0 FMUs (needs fmpy for the FMI headers)" ON)
option(AUVTRACK_SANITIZE "Build with AddressSanitizer + UndefinedBehaviorSanitizer" OFF)
option(AUVTRACK_INSTALL "Install the C++ library, headers and CMake config" ON)

list(APPEND CMAKE_MODULE_PATH "${CMAKE_CURRENT_SOURCE_DIR}/cmake")
include(AuvtrackDependencies)

if(AUVTRACK_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined -fno-sanitize-recover=all)
endif()

add_subdirectory(cpp)

if(AUVTRACK_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests/cpp)
endif()

if(AUVTRACK_BUILD_PYTHON)
  add_subdirectory(bindings)
endif()

if(AUVTRACK_BUILD_FMUS)
  # AUVTRACK_PORTABLE_FMUS: fmu/ is built by zig for glibc 2.28 in a sub-build instead.
  include(fmu/portable.cmake)
  if(NOT AUVTRACK_PORTABLE_FMUS)
    add_subdirectory(fmu)
  endif()
endif()
