# C++ examples; scripts/run_examples.sh runs every build/examples/example_* binary.
add_executable(example_controller_loop controller_loop.cpp)
target_link_libraries(example_controller_loop PRIVATE d2f_control d2f_core)
target_compile_definitions(example_controller_loop PRIVATE D2F_SCENES_DIR="${PROJECT_SOURCE_DIR}/scenes")
# Examples are tests: ctest runs this one too (so the sanitizer builds cover it).
if(D2F_BUILD_TESTS)
  add_test(NAME example.controller_loop COMMAND example_controller_loop)
endif()
