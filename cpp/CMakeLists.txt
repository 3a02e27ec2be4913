# d2f_control: the dependency-free part of the engine that a real-time controller links — errors,
# the joint-trajectory sampler and the C face (d2f/control.h). Built twice from the same sources: a
# static library inside d2f_core, and a shared one installed as d2f::control (find_package(d2f)).
# Every C++ source of the engine, its bindings and its tests sees Eigen through one configuration
# (src/core/eigen_checks.hpp: EIGEN_RUNTIME_NO_MALLOC with its assertion live in Release), forced in
# ahead of any Eigen header so that all of them agree (one definition of Eigen's inline functions).
set(D2F_EIGEN_CHECKS ${CMAKE_CURRENT_SOURCE_DIR}/src/core/eigen_checks.hpp)
set(D2F_EIGEN_CHECKS_OPTION "$<$<COMPILE_LANGUAGE:CXX>:SHELL:-include ${D2F_EIGEN_CHECKS}>")

set(D2F_CONTROL_SOURCES
  ${CMAKE_CURRENT_SOURCE_DIR}/src/core/error.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/src/spline/joint_trajectory.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/src/control/control.cpp)
foreach(kind STATIC SHARED)
  set(name d2f_control)
  if(kind STREQUAL SHARED)
    set(name d2f_control_shared)
  endif()
  add_library(${name} ${kind} ${D2F_CONTROL_SOURCES})
  target_include_directories(${name} PUBLIC
    $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
    $<INSTALL_INTERFACE:include>)
  target_link_libraries(${name} PRIVATE $<BUILD_INTERFACE:Eigen3::Eigen>)
  target_compile_options(${name} PRIVATE -Wall -Wextra -Wpedantic)
  if(kind STREQUAL STATIC)
    target_compile_options(${name} PUBLIC $<BUILD_INTERFACE:${D2F_EIGEN_CHECKS_OPTION}>)
  else()
    target_compile_options(${name} PRIVATE ${D2F_EIGEN_CHECKS_OPTION})
  endif()
endforeach()
set_target_properties(d2f_control_shared PROPERTIES OUTPUT_NAME d2f_control EXPORT_NAME control
  VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR})
add_library(d2f::control ALIAS d2f_control_shared)

# d2f_core: the C++ engine. One folder per area under include/d2f/ and src/ (docs/design.rst, Layers);
# each src/<area>/CMakeLists.txt adds its sources and the private libraries it links.
add_library(d2f_core STATIC)
add_library(d2f::core ALIAS d2f_core)
target_include_directories(d2f_core PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:include>)
target_link_libraries(d2f_core PUBLIC Eigen3::Eigen d2f_control)
target_compile_options(d2f_core PRIVATE -Wall -Wextra -Wpedantic)

foreach(area kin traj spline cloud sim rl)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/src/${area}/CMakeLists.txt)
    add_subdirectory(src/${area})
  endif()
endforeach()

if(D2F_BUILD_PYTHON)
  add_subdirectory(bindings)
endif()

# cmake --install: the controller library, its headers and a CMake package (find_package(d2f)).
# All in COMPONENT control, which a Python wheel leaves out (pyproject.toml: install.components).
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)
install(TARGETS d2f_control_shared EXPORT d2fTargets
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT control
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT control
  RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} COMPONENT control)
install(FILES include/d2f/control.h DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/d2f COMPONENT control)
install(EXPORT d2fTargets NAMESPACE d2f:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/d2f COMPONENT control)
configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/d2fConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/d2fConfig.cmake INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/d2f)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/d2fConfigVersion.cmake
  VERSION ${PROJECT_VERSION} COMPATIBILITY SameMajorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/d2fConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/d2fConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/d2f COMPONENT control)
