# d2f_core: the C++ engine. One folder per area under include/d2f/ and src/ (DESIGN.md, Layers);
# each src/<area>/CMakeLists.txt adds its sources and the private libraries it links.
add_library(d2f_core STATIC)
add_library(d2f::core ALIAS d2f_core)
target_include_directories(d2f_core PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:include>)
target_link_libraries(d2f_core PUBLIC Eigen3::Eigen)
target_compile_options(d2f_core PRIVATE -Wall -Wextra -Wpedantic)

foreach(area core kin traj spline cloud sim control)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/src/${area}/CMakeLists.txt)
    add_subdirectory(src/${area})
  endif()
endforeach()

if(D2F_BUILD_PYTHON)
  add_subdirectory(bindings)
endif()
