target_sources(pfem PRIVATE interface_mesh.cpp interface_kernel.cpp contact_state.cpp
  friction_registry.cpp)
# Friction laws: one file each, friction_<name>.cpp, defining `FrictionLawModel
# <name>_friction_law()` (friction_registry.hpp). A new law is a new file and its name here.
pfem_registry(friction_laws.inc FrictionLawModel friction_ _friction_law PFEM_FRICTION_LAWS
  frictionless coulomb norton_hoff)
