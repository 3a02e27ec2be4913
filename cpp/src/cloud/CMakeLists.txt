# cloud: PCL stays inside this folder (it compiles slowly).
target_sources(d2f_core PRIVATE points.cpp plane.cpp grasp.cpp)
target_include_directories(d2f_core SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
target_link_libraries(d2f_core PRIVATE ${PCL_LIBRARIES})
