# d2f._core: conversions only (docs/style.rst 1–2). One file per area.
find_package(Python 3.10 REQUIRED COMPONENTS Interpreter Development.Module)
find_package(pybind11 CONFIG QUIET)
if(NOT pybind11_FOUND)
  message(FATAL_ERROR "d2f: pybind11 was not found. Install it in the build's Python "
                      "(`pip install pybind11`, done by `make`).")
endif()

pybind11_add_module(_core module.cpp convert.cpp core.cpp kin.cpp spline.cpp traj.cpp control.cpp cloud.cpp sim.cpp rl.cpp)
target_link_libraries(_core PRIVATE d2f_core)
install(TARGETS _core LIBRARY DESTINATION d2f)
target_compile_definitions(_core PRIVATE D2F_VERSION="${PROJECT_VERSION}")
