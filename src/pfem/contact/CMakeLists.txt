# Sources of the contact stage.
target_sources(pfem PRIVATE)
