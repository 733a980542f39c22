// The closed set of kernel controllers, twin of controllers/registry.py: each law's spec struct in
// ControllerLaw (its `Law` names the class that runs it), each adapting law's state struct in
// ControllerState. The Python side moves a controller's kernel_spec() into the alternative of the
// same name (nnsmc_pin.boundary); a new controller is its spec header (nnsmc/), its class header
// (nnsmc/controllers/, included by controllers.cpp) and one entry in each list.
#pragma once

#include <memory>
#include <variant>

#include "adaptive_smc.hpp"
#include "nnsmc.hpp"
#include "pd.hpp"
#include "slotine_li.hpp"
#include "smc.hpp"
#include "super_twisting.hpp"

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

// The run's controller: the law that ControllerSpec names, built in place and visited (a closed set,
// as Pinocchio's joint variant); the hot calls go through its Controller interface. Only
// controllers.cpp sees the laws' classes (nnsmc/controllers/): it defines these members.
class AnyController {
 public:
  explicit AnyController(const ControllerSpec& spec);
  ~AnyController();
  AnyController(const AnyController&) = delete;
  AnyController& operator=(const AnyController&) = delete;

  Controller* operator->() { return active_; }
  const Controller* operator->() const { return active_; }

  // The adapted state after the run, or monostate for a law that does not adapt.
  ControllerState final_state() const;

 private:
  struct Laws;  // the variant of the law objects
  std::unique_ptr<Laws> laws_;
  Controller* active_ = nullptr;
};

}  // namespace nnsmc
