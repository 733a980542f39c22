// The closed set of kernel controllers, twin of controllers/registry.py: each law's spec struct in
// ControllerLaw (its `Law` names the class that runs it), each adapting law's state struct in
// ControllerState. The Python side moves a controller's kernel_spec() into the alternative of the
// same name (nnsmc_pin.boundary); a new controller is one header and one entry in each list.
#pragma once

#include <memory>
#include <type_traits>
#include <utility>
#include <variant>

#include "adaptive_smc.hpp"
#include "nnsmc.hpp"
#include "pd.hpp"
#include "slotine_li.hpp"
#include "smc.hpp"
#include "super_twisting.hpp"

namespace nnsmc {

using ControllerLaw = std::variant<PDSpec, SMCSpec, NNSMCSpec, AdaptiveSMCSpec, SlotineLiSpec, SuperTwistingSpec>;
using ControllerState =
    std::variant<std::monostate, NNSMCState, AdaptiveSMCState, SlotineLiState, SuperTwistingState>;

struct ControllerSpec {
  ModelHandle nominal;
  ControllerLaw law;
};
NNSMC_FIELDS(ControllerSpec, nominal, law)

template <class Law, class = void>
struct adapts : std::false_type {};
template <class Law>
struct adapts<Law, std::void_t<decltype(std::declval<const Law&>().final_state())>> : std::true_type {};

// The run's controller: the law that ControllerSpec names, built in place and visited (a closed set,
// as Pinocchio's joint variant); the hot calls go through its Controller interface.
class AnyController {
 public:
  explicit AnyController(const ControllerSpec& spec) {
    std::visit(
        [&](const auto& law) {
          using Law = typename std::decay_t<decltype(law)>::Law;
          active_ = &law_.template emplace<Law>(law, spec.nominal);
        },
        spec.law);
  }
  AnyController(const AnyController&) = delete;
  AnyController& operator=(const AnyController&) = delete;

  Controller* operator->() { return active_; }
  const Controller* operator->() const { return active_; }

  // The adapted state after the run, or monostate for a law that does not adapt.
  ControllerState final_state() const {
    return std::visit(
        [](const auto& law) -> ControllerState {
          using Law = std::decay_t<decltype(law)>;
          if constexpr (std::is_same_v<Law, std::monostate>) return std::monostate{};
          else if constexpr (adapts<Law>::value) return law.final_state();
          else return std::monostate{};
        },
        law_);
  }

 private:
  template <class>
  struct Objects;
  template <class... Specs>
  struct Objects<std::variant<Specs...>> {
    using type = std::variant<std::monostate, typename Specs::Law...>;
  };
  typename Objects<ControllerLaw>::type law_;
  Controller* active_ = nullptr;
};

}  // namespace nnsmc
