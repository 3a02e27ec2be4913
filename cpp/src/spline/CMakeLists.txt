target_sources(d2f_core PRIVATE pose_spline.cpp)
