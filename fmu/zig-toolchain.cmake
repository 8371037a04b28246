# CMake toolchain of the portable FMU build (fmu/portable.cmake): zig's clang for
# x86_64 Linux with glibc 2.28 symbol versions, libc++/libc++abi and LLVM's libunwind
# linked statically (docs/fmu.md#supported-platforms).
#
# AUVTRACK_ZIG_TOOLS names the directory with the wrappers fmu/portable.cmake writes
# (zig-clang, zig-clang++: CMake needs one compiler path, zig needs `zig cc`/`zig c++`
# plus the target). The build is not a cross build in CMake's sense (same system and
# processor as the host): the description programs it builds run on the build machine.
if(NOT AUVTRACK_ZIG_TOOLS OR NOT EXISTS "${AUVTRACK_ZIG_TOOLS}/zig-clang++")
  message(FATAL_ERROR "zig-toolchain.cmake: AUVTRACK_ZIG_TOOLS must name the directory with "
                      "zig-clang and zig-clang++ (written by fmu/portable.cmake)")
endif()
list(APPEND CMAKE_TRY_COMPILE_PLATFORM_VARIABLES AUVTRACK_ZIG_TOOLS)
set(CMAKE_C_COMPILER "${AUVTRACK_ZIG_TOOLS}/zig-clang")
set(CMAKE_CXX_COMPILER "${AUVTRACK_ZIG_TOOLS}/zig-clang++")
# The objects are ordinary x86_64 ELF objects: the host's binutils archive them.
find_program(AUVTRACK_HOST_AR NAMES ar REQUIRED)
find_program(AUVTRACK_HOST_RANLIB NAMES ranlib REQUIRED)
set(CMAKE_AR "${AUVTRACK_HOST_AR}" CACHE FILEPATH "Archiver of the portable FMU build")
set(CMAKE_RANLIB "${AUVTRACK_HOST_RANLIB}" CACHE FILEPATH "ranlib of the portable FMU build")
# zig's libc++, libc++abi and libunwind carry debug information (about 30 MB per
# binary); the regular Release build has none either.
set(_auv_shared_link "-Wl,--strip-debug")
# AUVTRACK_ZIG_DSO_FINI: the object of fmu/zig-dso-fini.c (static destructors of a shared
# object run when it is unloaded, which zig's link, without crtbegin, does not arrange).
if(AUVTRACK_ZIG_DSO_FINI)
  list(APPEND CMAKE_TRY_COMPILE_PLATFORM_VARIABLES AUVTRACK_ZIG_DSO_FINI)
  string(APPEND _auv_shared_link " ${AUVTRACK_ZIG_DSO_FINI}")
endif()
set(CMAKE_SHARED_LINKER_FLAGS_INIT "${_auv_shared_link}")
set(CMAKE_EXE_LINKER_FLAGS_INIT "-Wl,--strip-debug")
# AUVTRACK_ZIG_LIBGCC: the host's static libgcc.a, for the integer helpers (__divti3)
# libc++ needs. zig's own compiler_rt provides them too, but in one object that also
# defines weak sin, cos, exp, ...: once linked in for __divti3 (std::filesystem does),
# those replace glibc's libm functions and the results differ from the regular build's
# (and a description program's reference from its FMU's).
if(AUVTRACK_ZIG_LIBGCC)
  list(APPEND CMAKE_TRY_COMPILE_PLATFORM_VARIABLES AUVTRACK_ZIG_LIBGCC)
  set(CMAKE_C_STANDARD_LIBRARIES "${AUVTRACK_ZIG_LIBGCC}")
  set(CMAKE_CXX_STANDARD_LIBRARIES "${AUVTRACK_ZIG_LIBGCC}")
endif()
