// Frictionless contact: no tangential stress, a closed element is in the "stick" state (its
// only state besides open).
#include "pfem/contact/friction_law.hpp"

namespace pfem {

namespace {
class Frictionless : public FrictionLaw {
 public:
  FrictionResponse respond(const FrictionPoint&) const override { return {}; }
};
}  // namespace

FrictionLawModel frictionless_friction_law() {
  return {"frictionless", "no tangential stress", {},
          [](const ParameterValues&) { return std::make_shared<const Frictionless>(); }};
}

}  // namespace pfem
