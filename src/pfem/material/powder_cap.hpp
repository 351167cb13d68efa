// Elastoplastic cap model for powder compaction (SPEC §6.3, monograph §4.4.2): the surfaces and
// density hardening of the flow model, displacement based, rate-independent return mapping.
#pragma once
#include "pfem/material/material.hpp"

namespace pfem {

// Builds the model from a validated material config (type "powder_cap"); throws InputError
// naming the JSON path of a bad parameter.
std::unique_ptr<Material> make_powder_cap(const MaterialConfig& config);

}  // namespace pfem
