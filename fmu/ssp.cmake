# AUVPlantTracker.ssp: the SSP 1.0 system of AUVPlant and AUVTracker in closed loop
# (docs/fmu.md#the-ssp-of-auvplant-and-auvtracker), written by fmu/make_ssp.py from the
# two built FMUs (connectors, connections, units and the .ssv parameter set all come from
# their modelDescription.xml) into <build>/fmus, beside the FMUs. Included by
# fmu/CMakeLists.txt after the FMU targets; adds the file to _fmu_files (installed).

set(_auv_ssp "${AUVTRACK_FMU_DIR}/AUVPlantTracker.ssp")
add_custom_command(
  OUTPUT "${_auv_ssp}"
  COMMAND "${Python3_EXECUTABLE}" "${CMAKE_CURRENT_SOURCE_DIR}/make_ssp.py" "${_auv_ssp}"
          --component "plant=${AUVTRACK_FMU_DIR}/AUVPlant.fmu"
          --component "tracker=${AUVTRACK_FMU_DIR}/AUVTracker.fmu"
          --name AUVPlantTracker --generation-tool "auvtrack ${PROJECT_VERSION}"
  DEPENDS AUVPlant_fmu AUVTracker_fmu "${AUVTRACK_FMU_DIR}/AUVPlant.fmu"
          "${AUVTRACK_FMU_DIR}/AUVTracker.fmu" "${CMAKE_CURRENT_SOURCE_DIR}/make_ssp.py"
  COMMENT "Packaging AUVPlantTracker.ssp"
  VERBATIM)
add_custom_target(AUVPlantTracker_ssp ALL DEPENDS "${_auv_ssp}")
list(APPEND _fmu_files "${_auv_ssp}")
