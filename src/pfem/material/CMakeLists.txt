target_sources(pfem PRIVATE linear_elastic.cpp)
target_sources(pfem PRIVATE powder_flow.cpp powder_cap.cpp)
target_sources(pfem PRIVATE powder_surfaces.cpp)
