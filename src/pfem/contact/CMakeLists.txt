target_sources(pfem PRIVATE interface_mesh.cpp interface_kernel.cpp contact_state.cpp)
