# Included right after project() in the portable FMU sub-build (fmu/portable.cmake).
#
# Debian 12's SUNDIALSConfig.cmake looks for OpenMP (for its OpenMP vector, which
# auvtrack does not use) unless OpenMP::OpenMP_C exists; zig's clang has no OpenMP
# runtime. An empty OpenMP::OpenMP_C lets the configuration load; nothing auvtrack
# links (CVODE, the serial vector, the dense solver) uses it.
if(NOT TARGET OpenMP::OpenMP_C)
  add_library(OpenMP::OpenMP_C INTERFACE IMPORTED)
endif()
