# The engine's input types (no JSON here: io/ parses the case file into them).
target_sources(pfem PRIVATE parameters.cpp time_table.cpp solver_settings.cpp)
