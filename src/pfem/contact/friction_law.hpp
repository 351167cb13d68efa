// The friction-law seam of the ACIM interface elements (SPEC §5, monograph §3.4.7-3.4.9): given
// the normal pseudo-stress and the tangential strain of an interface element's step, a law
// returns the tangential pseudo-stress, its derivative and the element's contact state. Each
// law is one file that registers its name, its parameters and its factory
// (friction_registry.hpp); contact/interface_kernel.cpp calls it for every closed element.
#pragma once
#include "pfem/common/types.hpp"
#include "pfem/config/parameters.hpp"

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace pfem {

// State of an interface element in one Newton iteration: open, or closed and sticking (also
// "closed" for the laws without a stick state), or closed and slipping with the friction stress
// at +limit / -limit (Coulomb).
enum class ContactMode : int8_t { kUnset = 0, kOpen = 1, kStick = 2, kSlipPlus = 3, kSlipMinus = 4 };

// What a law sees at one closed interface element.
struct FrictionPoint {
  double sigma_n = 0;           // normal pseudo-stress K_N eps_N (<= 0 in contact)
  double normal_penalty = 0;    // K_N, MPa
  double tangent_penalty = 0;   // K_T, MPa
  double eps_t = 0;             // tangential strain of the step
  double sigma_t_n = 0;         // tangential stress carried from t_n (stick memory)
  double slip = 0;              // u_T = 2 h_c eps_T of the step, mm
  double dt = 0;                // s
  double hc = 0;                // virtual element height, mm
  double relative_density = 0;  // eta of the powder at the contact
  const Vec6* bN = nullptr;     // d eps_N / d du and d eps_T / d du (dof order p, q1, q2)
  const Vec6* bT = nullptr;
  const ContactMode* frozen = nullptr;  // a frozen closed state to keep (newton.contact_freeze_after)
};

struct FrictionResponse {
  double sigma_t = 0;                   // tangential pseudo-stress
  Vec6 dsigma_t = Vec6::Zero();         // d sigma_T / d du
  ContactMode mode = ContactMode::kStick;
  bool sliding = false;
  bool symmetric = true;                // false: the element's tangent is not symmetric
};

class FrictionLaw {
 public:
  virtual ~FrictionLaw() = default;
  virtual FrictionResponse respond(const FrictionPoint& point) const = 0;
};

// A law as the registry knows it: its case-file name, its parameters (validated by the case
// parser) and its factory.
struct FrictionLawModel {
  std::string name;
  std::string summary;  // one line
  std::vector<ParameterSpec> parameters;
  std::function<std::shared_ptr<const FrictionLaw>(const ParameterValues&)> make;
};

}  // namespace pfem
