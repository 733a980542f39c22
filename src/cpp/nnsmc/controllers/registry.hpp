// The closed set of kernel controllers, twin of controllers/registry.py, listed once: each law's
// spec header, its class header (in the block only the controllers unit reads), its spec struct in
// ControllerLaw (its `Law` names the class that runs it) and, if it adapts, its state struct in
// ControllerState. The Python side moves a controller's kernel_spec() into the alternative of the
// same name (nnsmc_pin.boundary). A new controller is its two headers and one line in each list
// here (CONTRIBUTING.md).
#pragma once

#include <memory>
#include <string>
#include <variant>

#include "nnsmc/api.hpp"
#include "nnsmc/controllers/adaptive_smc_spec.hpp"
#include "nnsmc/controllers/nnsmc_spec.hpp"
#include "nnsmc/controllers/pd_spec.hpp"
#include "nnsmc/controllers/slotine_li_spec.hpp"
#include "nnsmc/controllers/smc_spec.hpp"
#include "nnsmc/controllers/super_twisting_spec.hpp"

// The laws' classes, for controllers.cpp alone (it defines NNSMC_CONTROLLER_CLASSES): no other
// unit reads them, so editing a law rebuilds that unit only.
#ifdef NNSMC_CONTROLLER_CLASSES
#include "nnsmc/controllers/adaptive_smc.hpp"
#include "nnsmc/controllers/nnsmc.hpp"
#include "nnsmc/controllers/pd.hpp"
#include "nnsmc/controllers/slotine_li.hpp"
#include "nnsmc/controllers/smc.hpp"
#include "nnsmc/controllers/super_twisting.hpp"
#endif

namespace nnsmc {

class Controller;

using ControllerLaw = std::variant<PDSpec, SMCSpec, NNSMCSpec, AdaptiveSMCSpec, SlotineLiSpec, SuperTwistingSpec>;
using ControllerState =
    std::variant<std::monostate, NNSMCState, AdaptiveSMCState, SlotineLiState, SuperTwistingState>;

struct ControllerSpec {
  ModelHandle nominal;
  ControllerLaw law;
};
NNSMC_FIELDS(ControllerSpec, nominal, law)

// The law's parts that its class indexes without checks (the loop's, the run's and the step's law):
// every vector of size n, every block (5, n), Slotine-Li's theta and Gamma 10 per body; a
// std::invalid_argument naming the record's field, its size and the expected one. Shared by the run's
// check_spec (simulation/run_checks.hpp) and the controller step (controller_step.hpp).
NNSMC_API void check_controller(const ControllerSpec& controller, Eigen::Index n);

// The law's own period [s]: AdaptiveSMCSpec.dt, SuperTwistingSpec.dt, SlotineLiSpec.dt, or the NNSMC's
// model sensitivity's sqrt(2 scale) (its scale is dt^2 / 2); NaN for a law without one (PD, SMC, the
// finite-difference NNSMC). `field` receives the record's field it was read from (empty for none).
double law_period(const ControllerLaw& law, std::string& field);

// The run's controller: the law that ControllerSpec names, built in place and visited (a closed set,
// as Pinocchio's joint variant); the hot calls go through its Controller interface. Only
// controllers.cpp sees the laws' classes (nnsmc/controllers/): it defines these members.
class NNSMC_API AnyController {
 public:
  explicit AnyController(const ControllerSpec& spec);
  ~AnyController();
  AnyController(const AnyController&) = delete;
  AnyController& operator=(const AnyController&) = delete;

  Controller* operator->() { return active_; }
  const Controller* operator->() const { return active_; }

  // The adapted state after the run, or monostate for a law that does not adapt.
  ControllerState final_state() const;
  // Its inverse, a warm start: std::invalid_argument for another law's state (naming both) or wrong
  // sizes (naming the field). A law that does not adapt takes monostate only.
  void restore(const ControllerState& state);

 private:
  struct Laws;  // the variant of the law objects
  std::unique_ptr<Laws> laws_;
  Controller* active_ = nullptr;
};

}  // namespace nnsmc
