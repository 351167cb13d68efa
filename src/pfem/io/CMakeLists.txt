target_sources(pfem PRIVATE case.cpp parameter_block.cpp json_reader.cpp vtk_writer.cpp png_snapshot.cpp curve_plot.cpp sweep.cpp
  regions_config.cpp base64.cpp vtu_reader.cpp output_fields.cpp)
