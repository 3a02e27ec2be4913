target_sources(d2f_core PRIVATE robot_model.cpp urdf_checks.cpp)
target_link_libraries(d2f_core PRIVATE d2f_kdl)
