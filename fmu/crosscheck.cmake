# The cross-check files beside each FMU (docs/fmu.md#cross-check-files): <Name>_ref.opt,
# <Name>_ref.csv (at most 10 signals) and, for AUVPlant and AUVTracker, <Name>_in.csv,
# written by fmu/make_crosscheck.py, which co-simulates the built FMU with fmpy. Included
# by fmu/CMakeLists.txt after the FMU targets; adds the files to _fmu_files (installed).

function(auvtrack_add_crosscheck name)
  set(outputs "${AUVTRACK_FMU_DIR}/${name}_ref.csv" "${AUVTRACK_FMU_DIR}/${name}_ref.opt")
  if(name STREQUAL "AUVPlant" OR name STREQUAL "AUVTracker")
    list(APPEND outputs "${AUVTRACK_FMU_DIR}/${name}_in.csv")
  endif()
  add_custom_command(
    OUTPUT ${outputs}
    COMMAND "${Python3_EXECUTABLE}" "${CMAKE_CURRENT_SOURCE_DIR}/make_crosscheck.py"
            "${AUVTRACK_FMU_DIR}/${name}.fmu" "${AUVTRACK_FMU_DIR}"
    DEPENDS ${name}_fmu "${AUVTRACK_FMU_DIR}/${name}.fmu"
            "${CMAKE_CURRENT_SOURCE_DIR}/make_crosscheck.py"
    COMMENT "Cross-check files of ${name}.fmu"
    VERBATIM)
  add_custom_target(${name}_crosscheck ALL DEPENDS ${outputs})
  set(_fmu_files ${_fmu_files} ${outputs} PARENT_SCOPE)
endfunction()

foreach(_auv_name IN ITEMS AUVClosedLoop AUVPlant AUVTracker)
  auvtrack_add_crosscheck(${_auv_name})
endforeach()
