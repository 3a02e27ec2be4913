# C++ benchmarks: print tables, assert nothing (docs/style.rst 16). Driven by the bench/*.py scripts.
add_executable(bench_kinematics kinematics.cpp)
target_link_libraries(bench_kinematics PRIVATE d2f_core)
target_compile_definitions(bench_kinematics PRIVATE D2F_ROBOTS_DIR="${D2F_ROBOTS_DIR}")
add_executable(bench_control control.cpp)
target_link_libraries(bench_control PRIVATE d2f_control)
