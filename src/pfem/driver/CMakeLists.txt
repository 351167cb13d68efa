target_sources(pfem PRIVATE run_driver.cpp step_controller.cpp)
