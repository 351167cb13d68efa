# Sources of the fem stage.
target_sources(pfem PRIVATE)
