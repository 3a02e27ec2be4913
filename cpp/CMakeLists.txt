# d2f_core: the C++ engine. One folder per area under include/d2f/ and src/ (DESIGN.md, Layers).
add_library(d2f_core STATIC
  src/core/error.cpp
  src/kin/robot_model.cpp
)
add_library(d2f::core ALIAS d2f_core)
target_include_directories(d2f_core PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:include>)
target_link_libraries(d2f_core PUBLIC Eigen3::Eigen PRIVATE d2f_kdl)
target_compile_options(d2f_core PRIVATE -Wall -Wextra -Wpedantic)

if(D2F_BUILD_PYTHON)
  add_subdirectory(bindings)
endif()
