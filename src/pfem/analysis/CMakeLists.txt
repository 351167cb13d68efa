# Sources of the analysis stage.
target_sources(pfem PRIVATE)
