cmake_minimum_required(VERSION 3.18)
# C is enabled because SUNDIALS 7 built with MPI calls find_dependency(MPI) for C.
project(auvtrack VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(AUVTRACK_BUILD_TESTS "Build the GoogleTest suite" ON)
option(AUVTRACK_BUILD_PYTHON "Build the pybind11 module (set by scikit-build-core)" OFF)
option(AUVTRACK_BUILD_FMUS "Build the FMI 2.0 FMUs (needs fmpy for the FMI headers)" ON)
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
  add_subdirectory(fmu)
endif()
