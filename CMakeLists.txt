# d2f — Dream2Flow: robot manipulation by following imagined 3D object flow.
# One build for the C++ engine (d2f_core), its Python module (d2f._core), the C++ tests, benchmarks
# and examples. Driven by scikit-build-core (pyproject.toml) or plain CMake.
cmake_minimum_required(VERSION 3.22)
project(d2f VERSION 0.1.0 LANGUAGES C CXX)

option(D2F_BUILD_PYTHON "Build the d2f._core Python module" ON)
option(D2F_BUILD_TESTS "Build the C++ GoogleTest binaries" ON)
option(D2F_BUILD_BENCH "Build the C++ benchmark binaries" ON)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

# Sanitizers for the C++ tests (`make sanitize`, presets asan and tsan in CMakePresets.json):
# "address" = ASan + UBSan (GCC's -fsanitize=undefined set, none recovers), "thread" = TSan. Each in
# its own build tree.
set(D2F_SANITIZE "" CACHE STRING "Sanitizers: '' (none), 'address' (ASan+UBSan) or 'thread' (TSan)")
set_property(CACHE D2F_SANITIZE PROPERTY STRINGS "" address thread)
if(D2F_SANITIZE STREQUAL "address")
  set(D2F_SANITIZER_FLAGS -fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)
elseif(D2F_SANITIZE STREQUAL "thread")
  set(D2F_SANITIZER_FLAGS -fsanitize=thread -fno-omit-frame-pointer)
elseif(NOT D2F_SANITIZE STREQUAL "")
  message(FATAL_ERROR "D2F_SANITIZE must be '', 'address' or 'thread', got '${D2F_SANITIZE}'")
endif()
if(D2F_SANITIZER_FLAGS)
  add_compile_options(${D2F_SANITIZER_FLAGS})
  add_link_options(${D2F_SANITIZER_FLAGS})
endif()

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(D2fDependencies)

# Assets for C++ tests and examples: one resolver, defined here (docs/style.rst 17).
set(D2F_ROBOTS_DIR ${CMAKE_CURRENT_SOURCE_DIR}/robots)
get_filename_component(D2F_SHARED_DIR ${CMAKE_CURRENT_SOURCE_DIR}/../shared ABSOLUTE)
set(D2F_FIXTURES_DIR ${D2F_SHARED_DIR}/fixtures)

add_subdirectory(cpp)

if(D2F_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests/cpp)
endif()
if(D2F_BUILD_BENCH)
  add_subdirectory(bench)
endif()
option(D2F_BUILD_EXAMPLES "Build the C++ examples" ON)
if(D2F_BUILD_EXAMPLES)
  add_subdirectory(examples)
endif()

# In a wheel, the robot assets travel inside the package (resolved by d2f.robots).
if(SKBUILD)
  install(DIRECTORY robots/ DESTINATION d2f/_robots)
endif()
