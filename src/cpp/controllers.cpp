// The controllers' translation unit: the control laws (nnsmc/controllers/), the run's controller
// over them (AnyController, declared in nnsmc/controllers/registry.hpp) and the real-time controller
// step (nnsmc/controllers/controller_step.hpp, twin of nnsmc_pin/controllers/controller_step.py).
// A change to one law's header rebuilds this unit only.
//
// The step after its constructor is noexcept and allocates nothing: its vectors are sized in the
// constructor, and every assignment in it is between vectors of size nv (Eigen resizes, and so
// allocates, only on a size change).
#include <algorithm>
#include <cmath>
#include <initializer_list>
#include <limits>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <utility>

#define NNSMC_CONTROLLER_CLASSES  // the laws' classes of nnsmc/controllers/registry.hpp
#include "nnsmc/controllers/registry.hpp"

#include "nnsmc/controllers/controller.hpp"
#include "nnsmc/controllers/controller_step.hpp"
#include "nnsmc/controllers/controller_step_checks.hpp"
#include "nnsmc/model/dynamics.hpp"
#include "nnsmc/plant/actuators.hpp"

namespace nnsmc {

// The state record of a law that adapts (the type of its final_state()), monostate for the others;
// a law adapts if its state record is not monostate.
template <class Law, class = void>
struct state_of {
  using type = std::monostate;
};
template <class Law>
struct state_of<Law, std::void_t<decltype(std::declval<const Law&>().final_state())>> {
  using type = decltype(std::declval<const Law&>().final_state());
};
template <class Law>
using adapts = std::negation<std::is_same<typename state_of<Law>::type, std::monostate>>;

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

// The laws' shapes ---------------------------------------------------------------------------------

namespace {

std::string shape_of(Eigen::Index rows, Eigen::Index cols) {
  return "(" + std::to_string(rows) + ", " + std::to_string(cols) + ")";
}

// A field of a law's record: refused unless of shape (rows, cols), naming both and the fix.
template <class Block>
void check_shape(const char* record, const char* field, const Block& x, Eigen::Index rows, Eigen::Index cols) {
  if (x.rows() == rows && x.cols() == cols) return;
  throw std::invalid_argument(std::string(record) + "." + field + " has shape " + shape_of(x.rows(), x.cols()) +
                              ", expected " + shape_of(rows, cols) +
                              " for this nominal model: build the law on the model it runs on");
}

void check_vectors(const char* record, std::initializer_list<std::pair<const char*, const Vector*>> fields,
                   Eigen::Index n) {
  for (const auto& [field, x] : fields) check_shape(record, field, *x, n, 1);
}

}  // namespace

void check_controller(const ControllerSpec& controller, Eigen::Index n) {
  std::visit(
      [&](const auto& law) {
        using Spec = std::decay_t<decltype(law)>;
        const char* name = Fields<Spec>::name;
        if constexpr (std::is_same_v<Spec, PDSpec>) {
          check_vectors(name, {{"kp", &law.kp}, {"kd", &law.kd}}, n);
        } else if constexpr (std::is_same_v<Spec, SMCSpec>) {
          check_vectors(name, {{"slope", &law.slope}, {"robust_gain", &law.robust_gain},
                               {"switching_gain", &law.switching_gain}}, n);
        } else if constexpr (std::is_same_v<Spec, AdaptiveSMCSpec>) {
          check_vectors(name, {{"slope", &law.slope}, {"robust_gain", &law.robust_gain},
                               {"switching_gain", &law.switching_gain}, {"adaptation_rate", &law.adaptation_rate},
                               {"dead_zone", &law.dead_zone}, {"boundary_layer", &law.boundary_layer},
                               {"min_switching_gain", &law.min_switching_gain},
                               {"max_switching_gain", &law.max_switching_gain}}, n);
        } else if constexpr (std::is_same_v<Spec, SuperTwistingSpec>) {
          check_vectors(name, {{"slope", &law.slope}, {"robust_gain", &law.robust_gain}, {"k1", &law.k1},
                               {"k2", &law.k2}, {"integral_term", &law.integral_term}}, n);
        } else if constexpr (std::is_same_v<Spec, SlotineLiSpec>) {
          check_vectors(name, {{"slope", &law.slope}, {"damping", &law.damping}}, n);
          const Eigen::Index width = 10 * static_cast<Eigen::Index>(controller.nominal->model.njoints - 1);
          check_shape(name, "adaptation_gain", law.adaptation_gain, width, 1);
          check_shape(name, "parameters", law.parameters, width, 1);
        } else if constexpr (std::is_same_v<Spec, NNSMCSpec>) {
          check_shape(name, "weights", law.weights, 5, n);
          check_shape("AdaptationSpec", "lower", law.adaptation.lower, 5, n);
          check_shape("AdaptationSpec", "upper", law.adaptation.upper, 5, n);
          if (const auto* normalized = std::get_if<NormalizedStepSpec>(&law.adaptation.step)) {
            check_shape("NormalizedStepSpec", "max_step", normalized->max_step, 5, n);
            if (normalized->mean_square.size())
              check_shape("NormalizedStepSpec", "mean_square", normalized->mean_square, 5, n);
          } else {
            const GradientStepSpec& gradient = std::get<GradientStepSpec>(law.adaptation.step);
            check_shape("GradientStepSpec", "learning_rates", gradient.learning_rates, 5, n);
          }
          if (const auto* fd = std::get_if<FiniteDifferenceSensitivitySpec>(&law.sensitivity))
            for (const auto& [field, x] : {std::pair<const char*, const Vector*>{"estimate", &fd->estimate},
                                           {"q_previous", &fd->q_previous}, {"tau_previous", &fd->tau_previous},
                                           {"tau_before", &fd->tau_before}})
              if (x->size()) check_shape("FiniteDifferenceSensitivitySpec", field, *x, n, 1);
        }
      },
      controller.law);
}

double law_period(const ControllerLaw& law, std::string& field) {
  return std::visit(
      [&](const auto& spec) -> double {
        using Spec = std::decay_t<decltype(spec)>;
        if constexpr (std::is_same_v<Spec, AdaptiveSMCSpec> || std::is_same_v<Spec, SuperTwistingSpec> ||
                      std::is_same_v<Spec, SlotineLiSpec>) {
          field = std::string(Fields<Spec>::name) + ".dt";
          return spec.dt;
        } else if constexpr (std::is_same_v<Spec, NNSMCSpec>) {
          if (const auto* model = std::get_if<ModelSensitivitySpec>(&spec.sensitivity)) {
            field = "ModelSensitivitySpec.scale";
            return std::sqrt(2.0 * model->scale);
          }
        }
        field.clear();
        return std::numeric_limits<double>::quiet_NaN();
      },
      law);
}

// The real-time controller step -------------------------------------------------------------------

namespace {

bool finite(const Vector& x) noexcept {
  for (Eigen::Index i = 0; i < x.size(); ++i)
    if (!std::isfinite(x[i])) return false;
  return true;
}

}  // namespace

ControllerStep::ControllerStep(const ControllerStepSpec& spec)
    : spec_(step_checks::checked(spec)),
      n_(spec_.controller.nominal->nv()),
      controller_(spec_.controller),
      nominal_(std::make_unique<Dynamics>(*spec_.controller.nominal)),
      q_(Vector::Zero(n_)), v_(Vector::Zero(n_)),
      tau_law_(Vector::Constant(n_, std::numeric_limits<double>::quiet_NaN())),
      tau_sent_(Vector::Zero(n_)), q_good_(Vector::Zero(n_)), ref_(n_) {
  ref_.q.setZero();
  ref_.v.setZero();
  ref_.a.setZero();
}

ControllerStep::~ControllerStep() = default;

StepStatus ControllerStep::step(double t, Eigen::Ref<const Vector> q, Eigen::Ref<const Vector> v,
                                Eigen::Ref<Vector> tau) noexcept {
  const StepStatus status = command(t, q, v, tau);
  adapt();
  return status;
}

// The period grid: the first step starts the clock; after it, t - t_good must be m >= 1 periods
// (within time_tolerance of a period), with m - 1 <= max_missed missed (or faulted) ones. Anything
// else latches TIME_JUMP.
bool ControllerStep::clock_ok(double t) noexcept {
  if (latched_) return false;
  if (!std::isfinite(t)) {
    latched_ = true;
    return false;
  }
  if (!started_) {
    gap_ = 1;
    return true;
  }
  const double gap = (t - t_good_) / spec_.dt;
  const double m = std::nearbyint(gap);
  if (!(std::abs(gap - m) <= spec_.time_tolerance) || !(m >= 1.0) || m - 1.0 > static_cast<double>(spec_.max_missed)) {
    latched_ = true;
    return false;
  }
  gap_ = static_cast<long>(m);
  return true;
}

StepStatus ControllerStep::guard() const noexcept {
  if (!finite(q_) || !finite(v_)) return StepStatus::NON_FINITE_STATE;
  for (Eigen::Index i = 0; i < spec_.position_min.size(); ++i)
    if (q_[i] < spec_.position_min[i]) return StepStatus::OUT_OF_RANGE;
  for (Eigen::Index i = 0; i < spec_.position_max.size(); ++i)
    if (q_[i] > spec_.position_max[i]) return StepStatus::OUT_OF_RANGE;
  for (Eigen::Index i = 0; i < spec_.velocity_limit.size(); ++i)
    if (std::abs(v_[i]) > spec_.velocity_limit[i]) return StepStatus::OUT_OF_RANGE;
  if (!finite(ref_.q) || !finite(ref_.v) || !finite(ref_.a)) return StepStatus::NON_FINITE_REFERENCE;
  return StepStatus::OK;
}

// The safe command, through the torque limit only (a fault must not be slowed by the rate limit).
void ControllerStep::send_safe(Eigen::Ref<Vector> tau) noexcept {
  if (spec_.safe == SafeCommand::GRAVITY_HOLD && have_good_) {
    const Vector& gravity = nominal_->gravity(q_good_);
    for (Eigen::Index i = 0; i < n_; ++i)
      tau_sent_[i] = std::min(std::max(gravity[i], -spec_.limits.torque[i]), spec_.limits.torque[i]);
  } else {
    tau_sent_.setZero();
  }
  if (tau.size() == n_) tau = tau_sent_;
}

StepStatus ControllerStep::command(double t, Eigen::Ref<const Vector> q, Eigen::Ref<const Vector> v,
                                   Eigen::Ref<Vector> tau) noexcept {
  ++counters_.steps;
  pending_ = false;
  StepStatus status = StepStatus::OK;
  if (q.size() != n_ || v.size() != n_ || tau.size() != n_) {
    status = StepStatus::NON_FINITE_STATE;  // a frame of the wrong size is no state
    tau_law_.setConstant(std::numeric_limits<double>::quiet_NaN());
  } else if (!clock_ok(t)) {
    status = StepStatus::TIME_JUMP;
    tau_law_.setConstant(std::numeric_limits<double>::quiet_NaN());
  } else {
    t_ = t;
    q_ = q;
    v_ = v;
    sample_reference(spec_.reference, t, ref_);
    status = guard();
    // The law's torque is computed on a faulted state too (torque() changes nothing), so that
    // law_torque() is what the law would have commanded, as the simulator's log records it.
    controller_->torque(t, q_, v_, ref_, tau_law_);
    if (status == StepStatus::OK && !finite(tau_law_)) status = StepStatus::NON_FINITE_TORQUE;
  }
  if (faulted(status)) {
    switch (status) {
      case StepStatus::NON_FINITE_STATE: ++counters_.non_finite_state; break;
      case StepStatus::OUT_OF_RANGE: ++counters_.out_of_range; break;
      case StepStatus::NON_FINITE_REFERENCE: ++counters_.non_finite_reference; break;
      case StepStatus::TIME_JUMP: ++counters_.time_jump; break;
      default: ++counters_.non_finite_torque; break;
    }
    send_safe(tau);
    status_ = status;
    return status;
  }
  if (spec_.limits.limited) apply_limits(spec_.limits, tau_law_, spec_.dt, tau_sent_); else tau_sent_ = tau_law_;
  tau = tau_sent_;
  if (gap_ >= 2) {
    status = StepStatus::LATE;
    ++counters_.late;
    counters_.missed_periods += gap_ - 1;
  }
  started_ = have_good_ = true;
  t_good_ = t;
  q_good_ = q_;
  gap_ = 1;
  pending_ = true;
  status_ = status;
  return status;
}

void ControllerStep::adapt() noexcept {
  if (!pending_) return;
  pending_ = false;
  if (spec_.adapt) controller_->update(t_, q_, v_, ref_, tau_law_);
}

void ControllerStep::resume(double t) noexcept {
  latched_ = false;
  if (started_ && std::isfinite(t)) t_good_ = t - spec_.dt;
  else started_ = false;  // no clock yet (or no usable t): the next step starts it
}

ControllerState ControllerStep::state() const { return controller_.final_state(); }

void ControllerStep::restore(const ControllerState& state) { controller_.restore(state); }

int ControllerStep::gain_width() const { return controller_->gain_width(); }

void ControllerStep::log_gains(double* row) const { controller_->log_gains(row); }

}  // namespace nnsmc
