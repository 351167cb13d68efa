target_sources(pfem PRIVATE particle_generation.cpp model.cpp particle_merging.cpp body_remesher.cpp)
