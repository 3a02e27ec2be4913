# A separate project that uses an installed d2f the way a controller would: find_package + link.
cmake_minimum_required(VERSION 3.16)
project(d2f_consumer LANGUAGES C)
find_package(d2f 0.1 REQUIRED)
add_executable(consumer main.c)
target_link_libraries(consumer PRIVATE d2f::control)
set_target_properties(consumer PROPERTIES C_STANDARD 99 C_STANDARD_REQUIRED ON)
