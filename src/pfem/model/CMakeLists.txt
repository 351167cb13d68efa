target_sources(pfem PRIVATE particle_generation.cpp model.cpp)
