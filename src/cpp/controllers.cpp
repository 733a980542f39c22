// The controllers' translation unit: the control laws (nnsmc/controllers/) and the run's
// controller over them (AnyController, declared in nnsmc/controllers/registry.hpp). A change to one law's
// header rebuilds this unit only.
#include <type_traits>
#include <utility>

#define NNSMC_CONTROLLER_CLASSES  // the laws' classes of nnsmc/controllers/registry.hpp
#include "nnsmc/controllers/registry.hpp"

namespace nnsmc {

template <class Law, class = void>
struct adapts : std::false_type {};
template <class Law>
struct adapts<Law, std::void_t<decltype(std::declval<const Law&>().final_state())>> : std::true_type {};

template <class>
struct Objects;
template <class... Specs>
struct Objects<std::variant<Specs...>> {
  using type = std::variant<std::monostate, typename Specs::Law...>;
};

struct AnyController::Laws {
  typename Objects<ControllerLaw>::type law;
};

AnyController::AnyController(const ControllerSpec& spec) : laws_(std::make_unique<Laws>()) {
  std::visit(
      [&](const auto& law) {
        using Law = typename std::decay_t<decltype(law)>::Law;
        active_ = &laws_->law.template emplace<Law>(law, spec.nominal);
      },
      spec.law);
}

AnyController::~AnyController() = default;

ControllerState AnyController::final_state() const {
  return std::visit(
      [](const auto& law) -> ControllerState {
        using Law = std::decay_t<decltype(law)>;
        if constexpr (std::is_same_v<Law, std::monostate>) return std::monostate{};
        else if constexpr (adapts<Law>::value) return law.final_state();
        else return std::monostate{};
      },
      laws_->law);
}

}  // namespace nnsmc
