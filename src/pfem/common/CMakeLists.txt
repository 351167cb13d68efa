# Sources of the common stage.
target_sources(pfem PRIVATE)
