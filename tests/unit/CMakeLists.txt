# Unit tests, one executable per stage.
pfem_unit_test(test_geometry test_geometry.cpp)
pfem_unit_test(test_io test_io.cpp)
pfem_unit_test(test_case test_case.cpp)
pfem_unit_test(test_particle_generation test_particle_generation.cpp)
pfem_unit_test(test_fem test_fem.cpp)
pfem_unit_test(test_simulation test_simulation.cpp)
pfem_unit_test(test_contact test_contact.cpp)
pfem_unit_test(test_plot test_plot.cpp)
