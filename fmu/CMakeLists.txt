# FMI 2.0 and FMI 3.0 FMUs: AUVClosedLoop, AUVPlant, AUVTracker (docs/theory.md#fmus).
#
# Output: <build>/fmus/<Name>.fmu (FMI 2.0: modelDescription.xml,
# binaries/<platform>/<Name>.so, documentation/index.html), <build>/fmus/fmi3/<Name>.fmu
# (FMI 3.0, the same model and variable table behind the fmi3 shim), the cross-check
# files <build>/fmus/<Name>_ref.csv, _ref.opt, _in.csv (fmu/crosscheck.cmake),
# <build>/fmus/AUVPlantTracker.ssp (fmu/ssp.cmake) and
# <build>/fmus/runtime-dependencies.txt (the shared libraries beyond libc/libm the
# binaries need; empty unless SUNDIALS is MPI-enabled).
#
# The FMI headers come from the installed fmpy package (fmpy/c-code), located with the
# Python interpreter; without fmpy the FMU targets are skipped and the rest builds.
# modelDescription.xml and documentation/index.html are written at build time by a
# small host program linked with the same variable table as the binary.

if(AUVTRACK_SANITIZE)
  # Sanitized binaries need the sanitizer runtimes: the FMUs would not be self-contained.
  message(STATUS "auvtrack: FMUs skipped in the sanitizer build (AUVTRACK_SANITIZE=ON)")
  return()
endif()

# ---------------------------------------------------------------- FMI headers from fmpy
if(NOT Python3_EXECUTABLE)
  find_package(Python3 COMPONENTS Interpreter QUIET)
endif()
set(AUVTRACK_FMI2_INCLUDE_DIR "" CACHE PATH
    "Directory with fmi2Functions.h (default: fmpy/c-code of the Python interpreter)")
if(NOT AUVTRACK_FMI2_INCLUDE_DIR AND Python3_EXECUTABLE)
  execute_process(
    COMMAND "${Python3_EXECUTABLE}" -c
            "import fmpy, os; print(os.path.join(os.path.dirname(fmpy.__file__), 'c-code'))"
    OUTPUT_VARIABLE _auv_fmpy_ccode OUTPUT_STRIP_TRAILING_WHITESPACE
    ERROR_QUIET RESULT_VARIABLE _auv_fmpy_result)
  if(_auv_fmpy_result EQUAL 0 AND EXISTS "${_auv_fmpy_ccode}/fmi2Functions.h")
    set(_auv_fmi2_dir "${_auv_fmpy_ccode}")
  endif()
elseif(AUVTRACK_FMI2_INCLUDE_DIR)
  set(_auv_fmi2_dir "${AUVTRACK_FMI2_INCLUDE_DIR}")
endif()
if(NOT _auv_fmi2_dir OR NOT EXISTS "${_auv_fmi2_dir}/fmi2Functions.h")
  message(STATUS "auvtrack: FMUs skipped: fmpy (for its FMI 2.0 headers in fmpy/c-code) was "
                 "not found by the Python interpreter '${Python3_EXECUTABLE}'. Install fmpy "
                 "and pass -DPython3_EXECUTABLE=<python with fmpy>, or set "
                 "AUVTRACK_FMI2_INCLUDE_DIR.")
  return()
endif()
message(STATUS "auvtrack: FMI 2.0 headers from ${_auv_fmi2_dir}")

if(NOT CMAKE_SYSTEM_NAME STREQUAL "Linux")
  message(STATUS "auvtrack: FMUs skipped: only Linux binaries are built (${CMAKE_SYSTEM_NAME})")
  return()
endif()
if(CMAKE_SIZEOF_VOID_P EQUAL 8)
  set(AUVTRACK_FMU_PLATFORM linux64)
else()
  set(AUVTRACK_FMU_PLATFORM linux32)
endif()

set(AUVTRACK_FMU_DIR "${CMAKE_BINARY_DIR}/fmus")
file(MAKE_DIRECTORY "${AUVTRACK_FMU_DIR}")

# ---------------------------------------------------------------- runtime dependencies
# Debian 13's SUNDIALS 7 is built with MPI and its static core references MPI: a binary
# linking it needs libmpi at run time. Name the libraries here, once, so that the FMU
# documentation, docs/fmu.md and the dependency test all use this list.
set(AUVTRACK_FMU_RUNTIME_DEPENDENCIES "")
if(AUVTRACK_SUNDIALS_MPI)
  if(CMAKE_READELF)
    set(AUVTRACK_READELF "${CMAKE_READELF}")
  else()
    find_program(AUVTRACK_READELF NAMES readelf)
  endif()
  foreach(_lib IN LISTS MPI_C_LIBRARIES)
    get_filename_component(_name "${_lib}" NAME)
    if(_name MATCHES "^lib(c|m|dl|pthread|rt)\\.")
      continue()  # glibc's own split libraries
    endif()
    set(_soname "")
    if(AUVTRACK_READELF)
      execute_process(COMMAND "${AUVTRACK_READELF}" -d "${_lib}" OUTPUT_VARIABLE _dyn ERROR_QUIET)
      string(REGEX MATCH "Library soname: \\[([^]]+)\\]" _m "${_dyn}")
      set(_soname "${CMAKE_MATCH_1}")
    endif()
    if(NOT _soname)
      set(_soname "${_name}")
    endif()
    list(APPEND AUVTRACK_FMU_RUNTIME_DEPENDENCIES "${_soname}")
  endforeach()
  list(REMOVE_DUPLICATES AUVTRACK_FMU_RUNTIME_DEPENDENCIES)
  message(STATUS "auvtrack: SUNDIALS is MPI-enabled: the FMUs are NOT self-contained, they "
                 "need at run time: ${AUVTRACK_FMU_RUNTIME_DEPENDENCIES}")
else()
  message(STATUS "auvtrack: FMUs are self-contained (SUNDIALS, libstdc++, libgcc static; "
                 "runtime needs only libc, libm)")
endif()
string(REPLACE ";" "\n" _deps_text "${AUVTRACK_FMU_RUNTIME_DEPENDENCIES}")
if(_deps_text)
  string(APPEND _deps_text "\n")
endif()
file(WRITE "${CMAKE_CURRENT_BINARY_DIR}/runtime-dependencies.txt.in" "${_deps_text}")
configure_file("${CMAKE_CURRENT_BINARY_DIR}/runtime-dependencies.txt.in"
               "${AUVTRACK_FMU_DIR}/runtime-dependencies.txt" COPYONLY)  # rewritten on change
set(_describe_deps "")
foreach(_d IN LISTS AUVTRACK_FMU_RUNTIME_DEPENDENCIES)
  list(APPEND _describe_deps --runtime-dependency "${_d}")
endforeach()

# ---------------------------------------------------------------- the generic layer
set(_fmu_compile_options -Wall -Wextra -Wpedantic)

# The variable-table code and the shared auvtrack blocks: used by the binaries and by
# the description generators.
add_library(auvtrack_fmu_table OBJECT common/model.cpp common/signals.cpp)
target_link_libraries(auvtrack_fmu_table PUBLIC auvtrack::auvtrack)
target_compile_options(auvtrack_fmu_table PRIVATE ${_fmu_compile_options})
set_target_properties(auvtrack_fmu_table PROPERTIES POSITION_INDEPENDENT_CODE ON
                      CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)

# The version-independent instance state machine (no FMI header), linked only into the
# binaries, which carry libstdc++ statically (common/unload.cpp).
add_library(auvtrack_fmu_instance OBJECT common/instance.cpp common/unload.cpp)
target_compile_definitions(auvtrack_fmu_instance PRIVATE AUVTRACK_FMU_STATIC_LIBSTDCXX)
target_link_libraries(auvtrack_fmu_instance PUBLIC auvtrack::auvtrack)
target_compile_options(auvtrack_fmu_instance PRIVATE ${_fmu_compile_options})
set_target_properties(auvtrack_fmu_instance PROPERTIES POSITION_INDEPENDENT_CODE ON
                      CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)

# One ABI shim per FMI version: fmi2/fmi2_functions.cpp, fmi3/fmi3_functions.cpp (the
# headers of fmpy/c-code).
foreach(_v 2 3)
  add_library(auvtrack_fmi${_v} OBJECT fmi${_v}/fmi${_v}_functions.cpp)
  target_include_directories(auvtrack_fmi${_v} PRIVATE "${_auv_fmi2_dir}")
  target_link_libraries(auvtrack_fmi${_v} PUBLIC auvtrack::auvtrack)
  target_compile_options(auvtrack_fmi${_v} PRIVATE ${_fmu_compile_options})
  set_target_properties(auvtrack_fmi${_v} PROPERTIES POSITION_INDEPENDENT_CODE ON
                        CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
endforeach()

set(_fmu_files "")
set(_fmu3_files "")
if(CMAKE_SIZEOF_VOID_P EQUAL 8)
  set(AUVTRACK_FMU3_PLATFORM x86_64-linux)
else()
  set(AUVTRACK_FMU3_PLATFORM x86-linux)
endif()

# ---------------------------------------------------------------- one FMU
# <build>/fmus/<Name>.fmu (FMI 2.0) and <build>/fmus/fmi3/<Name>.fmu (FMI 3.0): the same
# model object and variable table, one binary per ABI shim.
function(auvtrack_add_fmu name)
  set(src "${CMAKE_CURRENT_SOURCE_DIR}/${name}")

  add_library(${name}_model OBJECT "${src}/${name}.cpp")
  target_link_libraries(${name}_model PUBLIC auvtrack::auvtrack)
  target_compile_options(${name}_model PRIVATE ${_fmu_compile_options})
  set_target_properties(${name}_model PROPERTIES POSITION_INDEPENDENT_CODE ON
                        CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)

  # The description generator: the same table, run on the build host.
  add_executable(${name}_describe common/describe.cpp $<TARGET_OBJECTS:${name}_model>
                                  $<TARGET_OBJECTS:auvtrack_fmu_table>)
  target_link_libraries(${name}_describe PRIVATE auvtrack::auvtrack)
  target_compile_options(${name}_describe PRIVATE ${_fmu_compile_options})

  foreach(version 2 3)
    if(version EQUAL 2)
      set(target ${name})
      set(stage "${CMAKE_CURRENT_BINARY_DIR}/stage/${name}")
      set(fmu "${AUVTRACK_FMU_DIR}/${name}.fmu")
      set(platform ${AUVTRACK_FMU_PLATFORM})
      set(extra_outputs "${AUVTRACK_FMU_DIR}/doc/${name}.variables.md")
      set(extra_args --markdown "${AUVTRACK_FMU_DIR}/doc/${name}.variables.md")
    else()
      set(target ${name}_fmi3)
      set(stage "${CMAKE_CURRENT_BINARY_DIR}/stage/fmi3/${name}")
      set(fmu "${AUVTRACK_FMU_DIR}/fmi3/${name}.fmu")
      set(platform ${AUVTRACK_FMU3_PLATFORM})
      set(extra_outputs "")
      set(extra_args "")
    endif()
    set(version_script "${CMAKE_CURRENT_SOURCE_DIR}/fmi${version}/exports.map")
    # The binary: only fmi2* / fmi3* exported, libstdc++/libgcc and SUNDIALS linked
    # statically.
    add_library(${target} SHARED $<TARGET_OBJECTS:${name}_model>
                                 $<TARGET_OBJECTS:auvtrack_fmu_table>
                                 $<TARGET_OBJECTS:auvtrack_fmu_instance>
                                 $<TARGET_OBJECTS:auvtrack_fmi${version}>)
    target_link_libraries(${target} PRIVATE auvtrack::auvtrack)
    # --gc-sections drops what nothing exported reaches, among it the std::random_device
    # code that the static libstdc++ carries along with std::runtime_error (and with it
    # glibc 2.36's arc4random).
    target_link_options(${target} PRIVATE -static-libstdc++ -static-libgcc
                        "-Wl,--version-script=${version_script}" -Wl,--no-undefined
                        -Wl,-z,defs -Wl,--gc-sections)
    set_target_properties(${target} PROPERTIES PREFIX "" OUTPUT_NAME ${name}
                          LIBRARY_OUTPUT_DIRECTORY "${CMAKE_CURRENT_BINARY_DIR}/lib/fmi${version}"
                          LINK_DEPENDS "${version_script}")

    add_custom_command(
      OUTPUT "${fmu}" ${extra_outputs}
      COMMAND "${CMAKE_COMMAND}" -E rm -rf "${stage}"
      COMMAND "${CMAKE_COMMAND}" -E make_directory "${stage}/binaries/${platform}"
      COMMAND $<TARGET_FILE:${name}_describe> "${stage}" --fmi-version ${version}
              --description "${src}/description.html" ${extra_args} ${_describe_deps}
      COMMAND "${CMAKE_COMMAND}" -E copy $<TARGET_FILE:${target}>
              "${stage}/binaries/${platform}/${name}.so"
      COMMAND "${CMAKE_COMMAND}" -E rm -f "${fmu}"
      COMMAND "${CMAKE_COMMAND}" -E make_directory "${AUVTRACK_FMU_DIR}/fmi3"
      # cmake -E tar archives paths relative to the working directory: run it in the stage.
      COMMAND "${CMAKE_COMMAND}" -E chdir "${stage}" "${CMAKE_COMMAND}" -E tar cf "${fmu}"
              --format=zip modelDescription.xml "binaries/${platform}/${name}.so"
              documentation/index.html
      DEPENDS ${target} ${name}_describe "${src}/description.html"
              "${AUVTRACK_FMU_DIR}/runtime-dependencies.txt"
      COMMENT "Packaging FMI ${version}.0 ${name}.fmu"
      VERBATIM)
    add_custom_target(${target}_fmu ALL DEPENDS "${fmu}")
  endforeach()
  set(_fmu_files ${_fmu_files} "${AUVTRACK_FMU_DIR}/${name}.fmu" PARENT_SCOPE)
  set(_fmu3_files ${_fmu3_files} "${AUVTRACK_FMU_DIR}/fmi3/${name}.fmu" PARENT_SCOPE)
endfunction()

auvtrack_add_fmu(AUVClosedLoop)
auvtrack_add_fmu(AUVPlant)
auvtrack_add_fmu(AUVTracker)

include("${CMAKE_CURRENT_SOURCE_DIR}/crosscheck.cmake")  # <Name>_ref.csv, _ref.opt, _in.csv
include("${CMAKE_CURRENT_SOURCE_DIR}/ssp.cmake")         # AUVPlantTracker.ssp

# ---------------------------------------------------------------- docs/fmu.md tables
# `cmake --build <build> --target auvtrack_fmu_docs` splices the generated variable
# tables into docs/fmu.md (tests/fmu/test_fmu_docs.py checks they match the FMUs).
add_custom_target(auvtrack_fmu_docs
  COMMAND "${CMAKE_COMMAND}" -DDOC=${PROJECT_SOURCE_DIR}/docs/fmu.md
          -DTABLES=${AUVTRACK_FMU_DIR}/doc -P "${CMAKE_CURRENT_SOURCE_DIR}/splice_docs.cmake"
  DEPENDS AUVClosedLoop_fmu AUVPlant_fmu AUVTracker_fmu
  COMMENT "Updating the variable tables in docs/fmu.md"
  VERBATIM)

# ---------------------------------------------------------------- install
if(SKBUILD)
  # scikit-build-core: ship the FMUs inside the Python package (auvtrack.fmu.path()).
  install(FILES ${_fmu_files} "${AUVTRACK_FMU_DIR}/runtime-dependencies.txt"
          DESTINATION auvtrack/fmus)
  install(FILES ${_fmu3_files} DESTINATION auvtrack/fmus/fmi3)
elseif(AUVTRACK_INSTALL)
  include(GNUInstallDirs)
  install(FILES ${_fmu_files} "${AUVTRACK_FMU_DIR}/runtime-dependencies.txt"
          DESTINATION ${CMAKE_INSTALL_DATADIR}/auvtrack/fmus)
  install(FILES ${_fmu3_files} DESTINATION ${CMAKE_INSTALL_DATADIR}/auvtrack/fmus/fmi3)
endif()
