# Portable FMU binaries (docs/fmu.md#supported-platforms), included by the top-level
# CMakeLists.txt before fmu/.
#
# Linked on this machine with its compiler, the FMU binaries would need this machine's
# glibc (Debian 12: 2.36): std::random_device's arc4random, the unwinder's
# _dl_find_object, the static libstdc++'s pthread symbols and __libc_single_threaded,
# and pow@GLIBC_2.29 from the step-size code inside the system's static CVODE. With
# AUVTRACK_PORTABLE_FMUS, fmu/ (with the core it links) is configured and built a second
# time, as a sub-build, by zig's clang for x86_64-linux-gnu.2.28 (fmu/zig-toolchain.cmake):
# glibc 2.28 symbol versions (pow binds to pow@GLIBC_2.2.5), libc++, libc++abi and LLVM's
# libunwind linked statically, the system's PIC static SUNDIALS and Eigen's headers as
# in the regular build. The sub-build builds whatever fmu/CMakeLists.txt defines; its
# <build>/fmus folder is copied into this build's <build>/fmus, and what it installs is
# installed from here. The regular fmu/ build is then not configured here.
#
# Default ON when zig is found (the ziglang package of the Python interpreter, or zig on
# PATH; AUVTRACK_ZIG overrides) and SUNDIALS is not MPI-enabled: with Debian 13's
# MPI-enabled SUNDIALS the FMUs need the system's libmpi, and so its glibc, anyway.

set(AUVTRACK_PORTABLE_FMUS_SUBBUILD OFF CACHE BOOL "Set in the portable FMU sub-build itself")
mark_as_advanced(AUVTRACK_PORTABLE_FMUS_SUBBUILD)
if(AUVTRACK_PORTABLE_FMUS_SUBBUILD)
  set(AUVTRACK_PORTABLE_FMUS OFF)
  message(STATUS "auvtrack: portable FMU sub-build (${CMAKE_CXX_COMPILER})")
  return()
endif()

# ---------------------------------------------------------------- zig
set(AUVTRACK_ZIG "" CACHE FILEPATH
    "zig for the portable FMUs (default: the ziglang package of the Python interpreter, else zig on PATH)")
set(_auv_zig "${AUVTRACK_ZIG}")
if(NOT _auv_zig)
  if(NOT Python3_EXECUTABLE)
    find_package(Python3 COMPONENTS Interpreter QUIET)
  endif()
  if(Python3_EXECUTABLE)
    execute_process(
      COMMAND "${Python3_EXECUTABLE}" -c
              "import ziglang, os; print(os.path.join(os.path.dirname(ziglang.__file__), 'zig'))"
      OUTPUT_VARIABLE _auv_zig_py OUTPUT_STRIP_TRAILING_WHITESPACE
      ERROR_QUIET RESULT_VARIABLE _auv_zig_result)
    if(_auv_zig_result EQUAL 0 AND EXISTS "${_auv_zig_py}")
      set(_auv_zig "${_auv_zig_py}")
    endif()
  endif()
endif()
if(NOT _auv_zig)
  find_program(AUVTRACK_ZIG_ON_PATH NAMES zig)
  mark_as_advanced(AUVTRACK_ZIG_ON_PATH)
  if(AUVTRACK_ZIG_ON_PATH)
    set(_auv_zig "${AUVTRACK_ZIG_ON_PATH}")
  endif()
endif()
set(_auv_zig_version "")
if(_auv_zig)
  execute_process(COMMAND "${_auv_zig}" version OUTPUT_VARIABLE _auv_zig_version
                  OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET RESULT_VARIABLE _auv_zig_result)
  if(NOT _auv_zig_result EQUAL 0)
    set(_auv_zig "")
  endif()
endif()

# ---------------------------------------------------------------- the option
set(_auv_portable_blocker "")
if(AUVTRACK_SANITIZE)
  set(_auv_portable_blocker "the sanitizer build builds no FMUs")
elseif(NOT CMAKE_SYSTEM_NAME STREQUAL "Linux" OR NOT CMAKE_SYSTEM_PROCESSOR MATCHES "^(x86_64|AMD64)$")
  set(_auv_portable_blocker "only x86_64 Linux binaries are built portably")
elseif(AUVTRACK_SUNDIALS_MPI)
  string(CONCAT _auv_portable_blocker "SUNDIALS is MPI-enabled: the FMUs need this "
                "machine's libmpi, and with it its glibc, anyway")
elseif(NOT _auv_zig)
  string(CONCAT _auv_portable_blocker "zig was not found (pip install ziglang into the "
                "Python interpreter '${Python3_EXECUTABLE}', or set AUVTRACK_ZIG)")
endif()
if(_auv_portable_blocker)
  set(_auv_portable_default OFF)
else()
  set(_auv_portable_default ON)
endif()
option(AUVTRACK_PORTABLE_FMUS
       "Build the FMU binaries with zig for glibc 2.28 and a static libc++ (fmu/portable.cmake)"
       ${_auv_portable_default})
if(NOT AUVTRACK_PORTABLE_FMUS)
  if(NOT AUVTRACK_SANITIZE)
    set(_auv_why "${_auv_portable_blocker}")
    if(NOT _auv_why)
      set(_auv_why "AUVTRACK_PORTABLE_FMUS=OFF")
    endif()
    message(STATUS "auvtrack: regular FMU build (${_auv_why}): the FMU binaries need this "
                   "machine's glibc version or newer")
  endif()
  return()
endif()
if(_auv_portable_blocker)
  message(FATAL_ERROR "auvtrack: AUVTRACK_PORTABLE_FMUS=ON, but ${_auv_portable_blocker}. "
                      "Configure with -DAUVTRACK_PORTABLE_FMUS=OFF for the regular FMU build.")
endif()

# ---------------------------------------------------------------- the sub-build
set(_auv_portable_dir "${CMAKE_BINARY_DIR}/fmu-portable")
set(_auv_portable_bin "${_auv_portable_dir}/build")
set(_auv_portable_stage "${_auv_portable_dir}/install")
set(_auv_portable_tools "${_auv_portable_dir}/tools")

# The compiler wrappers (fmu/zig-wrapper.in). configure_file leaves an unchanged file
# alone and file(COPY) keeps its time stamp: a compiler cache keyed on the compiler's
# mtime sees a new compiler only when zig or the wrapper changes.
set(AUVTRACK_ZIG "${_auv_zig}")
set(AUVTRACK_ZIG_VERSION "${_auv_zig_version}")
foreach(_auv_mode IN ITEMS cc c++)
  if(_auv_mode STREQUAL "cc")
    set(_auv_name zig-clang)
  else()
    set(_auv_name zig-clang++)
  endif()
  set(AUVTRACK_ZIG_MODE "${_auv_mode}")
  configure_file("${CMAKE_CURRENT_LIST_DIR}/zig-wrapper.in"
                 "${_auv_portable_dir}/wrappers/${_auv_name}" @ONLY)
  file(COPY "${_auv_portable_dir}/wrappers/${_auv_name}" DESTINATION "${_auv_portable_tools}"
       FILE_PERMISSIONS OWNER_READ OWNER_WRITE OWNER_EXECUTE GROUP_READ GROUP_EXECUTE
                        WORLD_READ WORLD_EXECUTE)
endforeach()

# The unload hook of the shared objects (fmu/zig-dso-fini.c) and the host's libgcc.a
# (fmu/zig-toolchain.cmake says why).
execute_process(
  COMMAND "${_auv_portable_tools}/zig-clang" -O2 -fPIC -Wall -Wextra -Werror -c
          "${CMAKE_CURRENT_LIST_DIR}/zig-dso-fini.c" -o "${_auv_portable_tools}/dso-fini.o"
  RESULT_VARIABLE _auv_result ERROR_VARIABLE _auv_error)
if(NOT _auv_result EQUAL 0)
  message(FATAL_ERROR "auvtrack: zig cannot compile fmu/zig-dso-fini.c: ${_auv_error}")
endif()
execute_process(COMMAND "${CMAKE_C_COMPILER}" -print-libgcc-file-name
                OUTPUT_VARIABLE _auv_libgcc OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
if(NOT EXISTS "${_auv_libgcc}")
  message(FATAL_ERROR "auvtrack: the portable FMU build needs the host's libgcc.a "
                      "(${CMAKE_C_COMPILER} -print-libgcc-file-name)")
endif()

set(_auv_portable_args
    -DAUVTRACK_ZIG_DSO_FINI:FILEPATH=${_auv_portable_tools}/dso-fini.o
    -DAUVTRACK_ZIG_LIBGCC:FILEPATH=${_auv_libgcc}
    -DCMAKE_TOOLCHAIN_FILE:FILEPATH=${CMAKE_CURRENT_LIST_DIR}/zig-toolchain.cmake
    -DAUVTRACK_ZIG_TOOLS:PATH=${_auv_portable_tools}
    -DCMAKE_PROJECT_INCLUDE:FILEPATH=${CMAKE_CURRENT_LIST_DIR}/zig-project.cmake
    -DAUVTRACK_PORTABLE_FMUS_SUBBUILD:BOOL=ON
    -DAUVTRACK_PORTABLE_FMUS:BOOL=OFF
    -DAUVTRACK_BUILD_FMUS:BOOL=ON
    -DAUVTRACK_BUILD_TESTS:BOOL=OFF
    -DAUVTRACK_BUILD_PYTHON:BOOL=OFF
    -DAUVTRACK_SANITIZE:BOOL=OFF
    # its install (of which this build installs the FMU folder) goes to the stage only
    -DAUVTRACK_INSTALL:BOOL=ON
    -DCMAKE_INSTALL_PREFIX:PATH=${_auv_portable_stage}
    -DCMAKE_INSTALL_DATADIR:PATH=share)
if(CMAKE_BUILD_TYPE)
  list(APPEND _auv_portable_args -DCMAKE_BUILD_TYPE:STRING=${CMAKE_BUILD_TYPE})
endif()
# What locates the dependencies and the FMI headers, and the compiler cache.
foreach(_auv_var IN ITEMS Python3_EXECUTABLE AUVTRACK_FMI2_INCLUDE_DIR CMAKE_PREFIX_PATH
                          SUNDIALS_DIR Eigen3_DIR CMAKE_MAKE_PROGRAM
                          CMAKE_C_COMPILER_LAUNCHER CMAKE_CXX_COMPILER_LAUNCHER)
  if(${_auv_var})
    list(APPEND _auv_portable_args "-D${_auv_var}:STRING=${${_auv_var}}")
  endif()
endforeach()

include(ExternalProject)
ExternalProject_Add(auvtrack_portable_fmus
  SOURCE_DIR "${PROJECT_SOURCE_DIR}"
  PREFIX "${_auv_portable_dir}"
  BINARY_DIR "${_auv_portable_bin}"
  INSTALL_DIR "${_auv_portable_stage}"
  CMAKE_CACHE_ARGS ${_auv_portable_args}
  BUILD_ALWAYS ON
  # The FMU folder (FMUs, references, runtime-dependencies.txt, variable tables) where
  # the FMU tests and tools expect it: <build>/fmus.
  INSTALL_COMMAND "${CMAKE_COMMAND}" --install "${_auv_portable_bin}"
  COMMAND "${CMAKE_COMMAND}" -E make_directory "${_auv_portable_bin}/fmus"
  COMMAND "${CMAKE_COMMAND}" -E copy_directory "${_auv_portable_bin}/fmus" "${CMAKE_BINARY_DIR}/fmus"
  USES_TERMINAL_CONFIGURE ON
  USES_TERMINAL_BUILD ON)

# `cmake --build <build> --target auvtrack_fmu_docs`, as in the regular build.
add_custom_target(auvtrack_fmu_docs
  COMMAND "${CMAKE_COMMAND}" --build "${_auv_portable_bin}" --target auvtrack_fmu_docs
  DEPENDS auvtrack_portable_fmus
  USES_TERMINAL VERBATIM)

# Install what the sub-build's fmu/ installs (share/auvtrack/fmus in its stage), where
# the regular fmu/ would install it. OPTIONAL: without fmpy the sub-build has no FMUs.
if(SKBUILD)
  install(DIRECTORY "${_auv_portable_stage}/share/auvtrack/fmus/" DESTINATION auvtrack/fmus
          OPTIONAL)
elseif(AUVTRACK_INSTALL)
  include(GNUInstallDirs)
  install(DIRECTORY "${_auv_portable_stage}/share/auvtrack/fmus/"
          DESTINATION ${CMAKE_INSTALL_DATADIR}/auvtrack/fmus OPTIONAL)
endif()

message(STATUS "auvtrack: portable FMUs: fmu/ is built by zig ${_auv_zig_version} "
               "(x86_64-linux-gnu.2.28, static libc++) in ${_auv_portable_bin}; the "
               "binaries need glibc >= 2.28 and no libstdc++")
