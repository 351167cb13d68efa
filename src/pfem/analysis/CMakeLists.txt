# Sources of the analysis stage.
target_sources(pfem PRIVATE material_point.cpp report.cpp regions.cpp)
