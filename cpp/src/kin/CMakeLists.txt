target_sources(d2f_core PRIVATE robot_model.cpp)
target_link_libraries(d2f_core PRIVATE d2f_kdl)
