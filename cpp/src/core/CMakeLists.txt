target_sources(d2f_core PRIVATE error.cpp)
