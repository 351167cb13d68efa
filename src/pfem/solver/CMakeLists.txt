target_sources(pfem PRIVATE sparse_system.cpp simulation.cpp assembler.cpp implicit_integrator.cpp
  prescribed_motion.cpp external_forces.cpp initial_state.cpp diagnostics.cpp)
