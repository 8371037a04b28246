# The pybind11 module auvtrack._core (built by scikit-build-core: pip install .).
# One binding file per public C++ header; module.cpp assembles the module.
set(PYBIND11_FINDPYTHON ON)
find_package(Python 3.9 REQUIRED COMPONENTS Interpreter Development.Module)

# pybind11 from pip: scikit-build-core usually puts it on the prefix path; otherwise ask
# the interpreter where its CMake config lives.
find_package(pybind11 3.0 CONFIG QUIET)
if(NOT pybind11_FOUND)
  execute_process(COMMAND "${Python_EXECUTABLE}" -m pybind11 --cmakedir
                  OUTPUT_VARIABLE _auv_pybind11_dir OUTPUT_STRIP_TRAILING_WHITESPACE
                  RESULT_VARIABLE _auv_pybind11_rc)
  if(NOT _auv_pybind11_rc EQUAL 0)
    message(FATAL_ERROR "pybind11 not found: pip install pybind11 into ${Python_EXECUTABLE}")
  endif()
  find_package(pybind11 3.0 CONFIG REQUIRED PATHS "${_auv_pybind11_dir}" NO_DEFAULT_PATH)
endif()
message(STATUS "auvtrack: pybind11 ${pybind11_VERSION}, Python ${Python_VERSION}")

pybind11_add_module(_core MODULE
  module.cpp
  errors.cpp
  vehicle.cpp
  path.cpp
  current.cpp
  reference.cpp
  controller.cpp
  adaptive.cpp
  simulator.cpp
  metrics.cpp
  batch.cpp
  scenario.cpp
)
target_link_libraries(_core PRIVATE auvtrack::auvtrack)
target_compile_options(_core PRIVATE -Wall -Wextra)

install(TARGETS _core LIBRARY DESTINATION auvtrack)
