# Sources of the transfer stage.
target_sources(pfem PRIVATE)
