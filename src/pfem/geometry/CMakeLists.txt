target_sources(pfem PRIVATE alpha_shape_mesh.cpp constrained_delaunay.cpp polygon.cpp wall_overlap.cpp)
