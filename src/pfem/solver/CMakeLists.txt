# Sources of the solver stage.
target_sources(pfem PRIVATE)
