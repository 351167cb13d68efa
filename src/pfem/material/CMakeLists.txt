target_sources(pfem PRIVATE material_registry.cpp powder_surfaces.cpp)
# Material models: one file each, <name>.cpp, defining `MaterialModel <name>_material()`
# (material_registry.hpp). A new model is a new file and its name here.
pfem_registry(material_models.inc MaterialModel "" _material PFEM_MATERIAL_MODELS
  linear_elastic powder_flow powder_cap)
