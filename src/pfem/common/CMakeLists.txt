# Sources of the common stage.
target_sources(pfem PRIVATE text_escape.cpp text_file.cpp)
