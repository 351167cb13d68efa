// Names of what a run writes: the history.csv columns, the summary.json keys the report reads,
// the region metric columns and the nodal quantities (probes, PNG colouring, VTU point fields).
// The driver writes from these lists and the case validator and the report check names against
// them, so a column or field is added in one place. docs/output.md describes each of them.
#pragma once
#include <string>
#include <vector>

namespace pfem {

struct OutputName {
  const char* name;
  const char* meaning;
};

// history.csv: the columns every run writes, in this order. After them come merged_particles
// (when remeshing.merge_distance > 0), bc<k>_fx, bc<k>_fy per Dirichlet condition, <tool>_fx,
// <tool>_fy per tool, <tool>_work per tool, one column per probe, then the region metrics.
inline constexpr OutputName kHistoryColumns[] = {
    {"increment", "number of the converged increment"},
    {"time", "s, time at its end"},
    {"dt", "s, its time step"},
    {"newton_iterations", "Newton iterations of the converged attempt"},
    {"residual", "final relative residual"},
    {"remeshed", "1 when the particles were re-triangulated before it"},
    {"triangles", "triangles in the mesh of all bodies"},
    {"free_particles", "particles in no triangle"},
    {"total_mass", "t, sum of the particle masses"},
    {"mesh_mass", "t, mass integrated over the mesh"},
    {"kinetic_energy", "N mm"},
    {"strain_energy", "N mm"},
    {"gravity_potential", "N mm"},
    {"external_work", "N mm, work of gravity and loads since t = 0"},
    {"contact_elements", "interface elements built"},
    {"active_contacts", "interface elements in contact"},
    {"sliding_contacts", "active elements that slip or flow"},
    {"max_penetration", "mm, largest penetration"},
    {"max_penetration_over_h", "largest penetration over the local spacing"},
    {"contact_overlaps", "boundary crossings no element holds apart"},
};
inline constexpr OutputName kMergedParticlesColumn = {"merged_particles",
                                                      "particles merged so far"};

// Per region R: R<suffix> for each of these, in this order (analysis/regions.cpp).
inline constexpr const char* kRegionColumnSuffixes[] = {
    "_mass", "_mass_fraction", "_fill_ratio", "_mean_density", "_bulk_density"};
// Transfer index of group G in region R: "G_in_R"; the inflow into a tracked region R:
// "others_in_R".
std::string group_in_region_column(const std::string& group, const std::string& region);
std::string others_in_region_column(const std::string& region);
// The group name others_in_region_column() takes: no group may be called so.
inline constexpr const char* kOthersGroupName = "others";

// summary.json scalars that describe the run (sizes, counts, status, times) rather than a
// result, so a sweep report does not plot them against the sweep variable.
inline constexpr OutputName kSummaryRunKeys[] = {
    {"case", "path of the case file"},
    {"status", "running, completed or failed"},
    {"message", "why it stopped, when it failed"},
    {"title", "the case's title"},
    {"particles", "particle count"},
    {"bodies", "body count"},
    {"triangles", "triangles of the last mesh"},
    {"free_particles", "particles in no triangle at the end"},
    {"increments", "converged increments"},
    {"cutbacks", "rejected increments"},
    {"newton_iterations", "Newton iterations in all"},
    {"final_time", "s, time reached"},
    {"end_time", "s, time asked for"},
    {"initial_mass", "t"},
    {"final_mass", "t"},
    {"relative_mass_change", "(final - initial) / initial mass"},
    {"snapshots", "frames written"},
    {"wall_time_s", "s of wall-clock time"},
};

// sweep.csv columns after "case" and the sweep variables, in this order (io/sweep.cpp).
inline constexpr OutputName kSweepRunColumns[] = {
    {"status", "the case's run status"},
    {"exit_code", "exit code of its pfem run"},
    {"wall_s", "s of wall-clock time of that run"},
};

// Nodal scalar quantities of the driver (run_driver.cpp nodal_quantity), in this order.
struct NodalQuantity {
  const char* name;
  const char* meaning;
  bool probe;  // a probe may average it
  bool vtu;    // written as a point field of every VTU frame
};
inline constexpr NodalQuantity kNodalQuantities[] = {
    {"ux", "mm, displacement x", true, false},
    {"uy", "mm, displacement y", true, false},
    {"vx", "mm/s, velocity x", true, false},
    {"vy", "mm/s, velocity y", true, false},
    {"x", "mm, current position x", true, false},
    {"y", "mm, current position y", true, false},
    {"sxx", "MPa, Cauchy stress", true, false},
    {"syy", "MPa", true, false},
    {"szz", "MPa, out of plane or hoop", true, false},
    {"sxy", "MPa", true, false},
    {"von_mises", "MPa, von Mises stress", true, true},
    {"pressure", "MPa, mean stress (sxx + syy + szz) / 3", true, true},
    {"density", "g/cm^3", true, true},
    {"body", "body index", false, true},
    {"boundary", "1 on a mesh boundary", false, true},
    {"mass", "t, particle mass", false, true},
    {"h", "mm, local particle spacing", false, true},
    {"contact_pressure", "MPa", false, true},
};

// PNG snapshots may also be coloured by the group index of regions' groups.
inline constexpr OutputName kGroupField = {"group", "index of the particle's group, -1 for none"};

std::vector<std::string> history_column_names();  // kHistoryColumns
std::vector<std::string> summary_run_keys();      // kSummaryRunKeys
std::vector<std::string> sweep_run_columns();     // kSweepRunColumns
std::vector<std::string> probe_quantities();      // kNodalQuantities with `probe`
std::vector<std::string> vtu_scalar_fields();     // kNodalQuantities with `vtu`
std::vector<std::string> png_fields();            // every nodal quantity, then "group"

}  // namespace pfem
