# SUNDIALS 7.1's exported SUNDIALS::cvode_static lists SUNDIALS::core_shared in its link
# interface (seen on Debian 13): linking it would make every binary load
# libsundials_core.so at run time, so the Python module and the FMUs would not be
# statically linked. Point it at SUNDIALS::core_static instead. Used by the build and by
# the installed auvtrackConfig.cmake (after find_dependency(SUNDIALS)).
if(TARGET SUNDIALS::cvode_static AND TARGET SUNDIALS::core_static)
  get_target_property(_auvtrack_cvode_libs SUNDIALS::cvode_static INTERFACE_LINK_LIBRARIES)
  if(_auvtrack_cvode_libs AND "SUNDIALS::core_shared" IN_LIST _auvtrack_cvode_libs)
    list(REMOVE_ITEM _auvtrack_cvode_libs SUNDIALS::core_shared)
    list(APPEND _auvtrack_cvode_libs SUNDIALS::core_static)
    set_target_properties(SUNDIALS::cvode_static PROPERTIES
                          INTERFACE_LINK_LIBRARIES "${_auvtrack_cvode_libs}")
  endif()
  unset(_auvtrack_cvode_libs)
endif()
