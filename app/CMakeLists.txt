add_executable(pfem_cli main.cpp plot_command.cpp report_command.cpp)
set_target_properties(pfem_cli PROPERTIES OUTPUT_NAME pfem)
target_link_libraries(pfem_cli PRIVATE pfem CLI11::CLI11)
