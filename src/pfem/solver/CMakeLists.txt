target_sources(pfem PRIVATE sparse_system.cpp simulation.cpp)
