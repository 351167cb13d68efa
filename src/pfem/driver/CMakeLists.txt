target_sources(pfem PRIVATE run_driver.cpp)
