# Sources of the material stage.
target_sources(pfem PRIVATE)
