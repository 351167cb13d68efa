target_sources(pfem PRIVATE state_transfer.cpp)
