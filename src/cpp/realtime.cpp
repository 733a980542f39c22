// The real-time family's translation unit: the controller step (nnsmc/realtime/controller_step.hpp),
// twin of nnsmc_pin/realtime/controller_step.py. Everything after the constructor is noexcept and
// allocates nothing: the vectors are sized here, and every assignment below is between vectors of
// size nv (Eigen resizes, and so allocates, only on a size change).
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "nnsmc/controllers/controller.hpp"
#include "nnsmc/model/dynamics.hpp"
#include "nnsmc/plant/actuators.hpp"
#include "nnsmc/realtime/controller_step.hpp"
#include "nnsmc/simulation/run_checks.hpp"

namespace nnsmc {

namespace {

constexpr double kGridTolerance = 1e-6;  // |gap - m| in periods: a step on the period grid

std::string number(double x) { return std::to_string(x); }

// A guard vector: empty, or one finite-or-infinite number per joint.
void check_guard(const Vector& x, Eigen::Index n, const char* name) {
  if (x.size() != 0 && x.size() != n)
    throw std::invalid_argument(std::string("ControllerStepSpec.") + name + " has " + std::to_string(x.size()) +
                                " entries, expected 0 (no bound) or " + std::to_string(n));
  for (Eigen::Index i = 0; i < x.size(); ++i)
    if (std::isnan(x[i]))
      throw std::invalid_argument(std::string("ControllerStepSpec.") + name + " has NaN at joint " +
                                  std::to_string(i) + ": give a number or inf for no bound");
}

const ControllerStepSpec& checked(const ControllerStepSpec& spec) {
  if (!spec.controller.nominal) throw std::invalid_argument("ControllerStepSpec.controller has no nominal model");
  const Eigen::Index n = spec.controller.nominal->nv();
  if (reference_dof(spec.reference) != n)
    throw std::invalid_argument("ControllerStepSpec.reference drives " + std::to_string(reference_dof(spec.reference)) +
                                " joints, the nominal model has " + std::to_string(n));
  check_reference(spec.reference, n);
  check_controller(spec.controller, n);
  if (!(spec.dt > 0.0) || !std::isfinite(spec.dt))
    throw std::invalid_argument("ControllerStepSpec.dt is " + number(spec.dt) + ", expected a period > 0 [s]");
  const ActuatorSpec& limits = spec.limits;
  if (limits.torque.size() != n || (limits.rate.size() && limits.rate.size() != n))
    throw std::invalid_argument("ControllerStepSpec.limits: one torque limit per joint (inf for none) and no rate "
                                "limit or one per joint");
  for (Eigen::Index i = 0; i < n; ++i)
    if (!(limits.torque[i] > 0.0) || (limits.rate.size() && !(limits.rate[i] > 0.0)))
      throw std::invalid_argument("ControllerStepSpec.limits at joint " + std::to_string(i) +
                                  ": the torque and rate limits must be > 0 (inf for none)");
  check_guard(spec.position_min, n, "position_min");
  check_guard(spec.position_max, n, "position_max");
  check_guard(spec.velocity_limit, n, "velocity_limit");
  if (spec.position_min.size() && spec.position_max.size())
    for (Eigen::Index i = 0; i < n; ++i)
      if (!(spec.position_min[i] < spec.position_max[i]))
        throw std::invalid_argument("ControllerStepSpec.position_min >= position_max at joint " + std::to_string(i));
  for (Eigen::Index i = 0; i < spec.velocity_limit.size(); ++i)
    if (!(spec.velocity_limit[i] > 0.0))
      throw std::invalid_argument("ControllerStepSpec.velocity_limit at joint " + std::to_string(i) +
                                  " must be > 0 (inf for none)");
  if (spec.max_missed < 0)
    throw std::invalid_argument("ControllerStepSpec.max_missed is " + std::to_string(spec.max_missed) +
                                ", expected >= 0 periods");
  if (spec.safe != SafeCommand::GRAVITY_HOLD && spec.safe != SafeCommand::ZERO)
    throw std::invalid_argument("ControllerStepSpec.safe is not a SafeCommand");
  const bool generated = spec.dynamics == RigidBodyTerms::GENERATED;
  if ((spec.controller.nominal->generated != nullptr) != generated)
    throw std::invalid_argument(std::string("ControllerStepSpec.dynamics is ") + (generated ? "generated" : "pinocchio") +
                                ", but the nominal model evaluates by the other dynamics");
  return spec;
}

bool finite(const Vector& x) noexcept {
  for (Eigen::Index i = 0; i < x.size(); ++i)
    if (!std::isfinite(x[i])) return false;
  return true;
}

}  // namespace

ControllerStep::ControllerStep(const ControllerStepSpec& spec)
    : spec_(checked(spec)),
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
// (within kGridTolerance), with m - 1 <= max_missed missed ones. Anything else latches TIME_JUMP.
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
  if (!(std::abs(gap - m) <= kGridTolerance) || !(m >= 1.0) || m - 1.0 > static_cast<double>(spec_.max_missed)) {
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
