// The controllers' translation unit: the control laws (nnsmc/controllers/) and the run's
// controller over them (AnyController, declared in nnsmc/controllers/registry.hpp). A change to one law's
// header rebuilds this unit only.
#include <stdexcept>
#include <string>
#include <type_traits>
#include <utility>

#define NNSMC_CONTROLLER_CLASSES  // the laws' classes of nnsmc/controllers/registry.hpp
#include "nnsmc/controllers/registry.hpp"

namespace nnsmc {

template <class Law, class = void>
struct adapts : std::false_type {};
template <class Law>
struct adapts<Law, std::void_t<decltype(std::declval<const Law&>().final_state())>> : std::true_type {};

// The state record of a law that adapts, monostate for the others.
template <class Law, class = void>
struct state_of {
  using type = std::monostate;
};
template <class Law>
struct state_of<Law, std::void_t<decltype(std::declval<const Law&>().final_state())>> {
  using type = decltype(std::declval<const Law&>().final_state());
};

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

namespace {

// The record's name of a state alternative ("None" for monostate, as in Python).
template <class State>
std::string state_name() {
  if constexpr (std::is_same_v<State, std::monostate>) return "None";
  else return Fields<State>::name;
}

}  // namespace

void AnyController::restore(const ControllerState& state) {
  std::visit(
      [&](auto& law) {
        using Law = std::decay_t<decltype(law)>;
        using Expected = typename state_of<Law>::type;
        if (const Expected* own = std::get_if<Expected>(&state)) {
          if constexpr (adapts<Law>::value) law.restore(*own);
          return;
        }
        const std::string given = std::visit(
            [](const auto& s) { return state_name<std::decay_t<decltype(s)>>(); }, state);
        throw std::invalid_argument("cannot restore a " + given + " into a law whose adapted state is " +
                                    state_name<Expected>() + ": restore the state of the same law");
      },
      laws_->law);
}

}  // namespace nnsmc
