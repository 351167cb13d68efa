// Flow model for metal powders (SPEC §6.2, monograph Appendix A): Drucker-Prager + elliptic cap,
// hardened by the maximum relative density reached, integrated with IMPL-EX.
#pragma once
#include "pfem/material/material.hpp"

namespace pfem {

// Builds the model from a validated material config (type "powder_flow"); throws InputError
// naming the JSON path of a bad parameter.
std::unique_ptr<Material> make_powder_flow(const MaterialConfig& config);

}  // namespace pfem
