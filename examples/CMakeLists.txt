# C++ examples; scripts/run_examples.sh runs every build/examples/example_* binary.
add_executable(example_controller_loop controller_loop.cpp)
target_link_libraries(example_controller_loop PRIVATE d2f_control)
