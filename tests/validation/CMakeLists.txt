# Validation tests: each compares computed numbers with analytic or published references.
foreach(case fem_patch lame_cylinder cantilever self_weight_column large_rotation newmark_energy
             bossak_dissipation remesh_invariance smoothing_two_zones
             contact_patch disc_drop hertz hertz_friction axisym_punch incline_friction
             body_body_impact matpoint_flow_model matpoint_cap cylinder_compaction powder_at_rest
             locking_punch column_collapse transfer_sweep)
  pfem_validation_test(${case} ${case}.cpp)
endforeach()
