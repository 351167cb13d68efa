target_sources(pfem PRIVATE linear_elastic.cpp)
