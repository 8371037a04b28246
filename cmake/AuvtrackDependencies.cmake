# Third-party dependencies of the core: Eigen 3 and SUNDIALS CVODE (static).
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(SUNDIALS REQUIRED CONFIG)
message(STATUS "auvtrack: SUNDIALS ${SUNDIALS_VERSION}")
include(${CMAKE_CURRENT_LIST_DIR}/auvtrackSundialsStaticCore.cmake)

# One interface target carrying everything needed to link CVODE statically.
add_library(auvtrack_sundials INTERFACE)
if(TARGET SUNDIALS::cvode_static)
  target_link_libraries(auvtrack_sundials INTERFACE SUNDIALS::cvode_static)
else()
  message(FATAL_ERROR "auvtrack needs the static CVODE library (SUNDIALS::cvode_static)")
endif()
# SUNDIALS 7 splits the core (contexts, errors) into its own library.
if(TARGET SUNDIALS::core_static)
  target_link_libraries(auvtrack_sundials INTERFACE SUNDIALS::core_static)
endif()

# Debian 13's SUNDIALS 7 is built with MPI: sundials_types.h includes mpi.h and
# libsundials_core.a references MPI symbols. Record it so the FMU checks know.
set(AUVTRACK_SUNDIALS_MPI OFF)
find_path(AUVTRACK_SUNDIALS_CONFIG_DIR sundials/sundials_config.h)
if(SUNDIALS_VERSION VERSION_GREATER_EQUAL 7 AND AUVTRACK_SUNDIALS_CONFIG_DIR)
  # 6.x also defines SUNDIALS_MPI_ENABLED 1 on Debian, but only 7.x puts MPI into
  # the serial core (sundials_types.h includes mpi.h, SUNComm is MPI_Comm).
  file(STRINGS "${AUVTRACK_SUNDIALS_CONFIG_DIR}/sundials/sundials_config.h" _auv_mpi
       REGEX "^#define SUNDIALS_MPI_ENABLED 1")
  if(_auv_mpi)
    set(AUVTRACK_SUNDIALS_MPI ON)
  endif()
endif()
if(AUVTRACK_SUNDIALS_MPI)
  find_package(MPI REQUIRED COMPONENTS C)
  target_link_libraries(auvtrack_sundials INTERFACE MPI::MPI_C)
  # Only MPI's C API is used: keep mpi.h from declaring its C++ bindings (Open MPI 4,
  # MPICH), so no object references their symbols (Open MPI 5, Debian 13, has none).
  target_compile_definitions(auvtrack_sundials INTERFACE OMPI_SKIP_MPICXX MPICH_SKIP_MPICXX)
  message(STATUS "auvtrack: SUNDIALS is built with MPI: binaries linking it statically need libmpi at run time")
endif()
