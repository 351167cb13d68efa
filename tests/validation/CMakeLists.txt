# Validation tests: each compares computed numbers with analytic or published references.
foreach(case fem_patch lame_cylinder cantilever self_weight_column large_rotation newmark_energy
             bossak_dissipation remesh_invariance smoothing_two_zones
             contact_patch disc_drop hertz hertz_friction axisym_punch incline_friction
             body_body_impact matpoint_flow_model matpoint_cap cylinder_compaction powder_at_rest
             locking_punch column_collapse transfer_sweep industrial_compaction)
  pfem_validation_test(${case} ${case}.cpp)
endforeach()
# The five-width transfer sweep is the longest test (about 5 min on 2 cores): a high COST makes
# ctest start it first on a fresh build (no timing data yet), so the others run beside it.
set_tests_properties(validation.transfer_sweep PROPERTIES COST 10000)
