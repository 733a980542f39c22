// The checks of a controller step's record (ControllerStepSpec), made once in the step's constructor
// (controllers.cpp): the nominal model, the reference, the law's shapes and period, the limits, the
// guards, the clock's bounds and the closed sets. Each refusal is a std::invalid_argument naming the
// field, its value and what is expected. Read by controllers.cpp alone.
#pragma once

#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>

#include "nnsmc/controllers/controller_step_spec.hpp"

namespace nnsmc {
namespace step_checks {

inline std::string number(double x) {
  char text[32];
  std::snprintf(text, sizeof text, "%.17g", x);
  return text;
}

inline std::string numbers(const Vector& x) {
  std::string text = "[";
  for (Eigen::Index i = 0; i < x.size(); ++i) text += (i ? ", " : "") + number(x[i]);
  return text + "]";
}

inline std::string field(const char* name) { return std::string("ControllerStepSpec.") + name; }

// A guard vector: empty, or one finite-or-infinite number per joint.
inline void check_guard(const Vector& x, Eigen::Index n, const char* name) {
  if (x.size() != 0 && x.size() != n)
    throw std::invalid_argument(field(name) + " has " + std::to_string(x.size()) +
                                " entries, expected 0 (no bound) or " +
                                std::to_string(n) + " (one per joint)");
  for (Eigen::Index i = 0; i < x.size(); ++i)
    if (std::isnan(x[i]))
      throw std::invalid_argument(field(name) + " is NaN at joint " + std::to_string(i) + " of " + numbers(x) +
                                  ": give a number, or inf for no bound");
}

inline const ControllerStepSpec& checked(const ControllerStepSpec& spec) {
  if (!spec.controller.nominal)
    throw std::invalid_argument("ControllerStepSpec.controller has no nominal model: give the law's robot");
  const Eigen::Index n = spec.controller.nominal->nv();
  if (reference_dof(spec.reference) != n)
    throw std::invalid_argument("ControllerStepSpec.reference drives " + std::to_string(reference_dof(spec.reference)) +
                                " joints, the nominal model has " + std::to_string(n) +
                                ": give a reference of the law's robot");
  check_reference(spec.reference, n);
  check_controller(spec.controller, n);
  if (!(spec.dt > 0.0) || !std::isfinite(spec.dt))
    throw std::invalid_argument(field("dt") + " is " + number(spec.dt) + ", expected a finite period > 0 [s]");
  std::string own;
  const double period = law_period(spec.controller.law, own);
  if (!own.empty()) {
    if (!(std::abs(period - spec.dt) <= 1e-9 * spec.dt))
      throw std::invalid_argument(field("dt") + " is " + number(spec.dt) + " s, but the law's own period (" + own +
                                  ") is " + number(period) + " s: build the law with the step's period");
  }
  const ActuatorSpec& limits = spec.limits;
  if (limits.torque.size() != n || (limits.rate.size() && limits.rate.size() != n))
    throw std::invalid_argument(field("limits") + " has " + std::to_string(limits.torque.size()) + " torque and " +
                                std::to_string(limits.rate.size()) + " rate limits, expected " + std::to_string(n) +
                                " torque limits (inf for none) and 0 or " + std::to_string(n) + " rate limits");
  for (Eigen::Index i = 0; i < n; ++i) {
    if (!(limits.torque[i] > 0.0))
      throw std::invalid_argument(field("limits") + ".torque is " + number(limits.torque[i]) + " at joint " +
                                  std::to_string(i) + ", expected > 0 [N m] (inf for none)");
    if (limits.rate.size() && !(limits.rate[i] > 0.0))
      throw std::invalid_argument(field("limits") + ".rate is " + number(limits.rate[i]) + " at joint " +
                                  std::to_string(i) + ", expected > 0 [N m/s] (inf for none)");
  }
  check_guard(spec.position_min, n, "position_min");
  check_guard(spec.position_max, n, "position_max");
  check_guard(spec.velocity_limit, n, "velocity_limit");
  if (spec.position_min.size() && spec.position_max.size())
    for (Eigen::Index i = 0; i < n; ++i)
      if (!(spec.position_min[i] < spec.position_max[i]))
        throw std::invalid_argument(field("position_min") + " " + number(spec.position_min[i]) + " >= position_max " +
                                    number(spec.position_max[i]) + " [rad] at joint " + std::to_string(i) +
                                    ": swap them or widen the range");
  for (Eigen::Index i = 0; i < spec.velocity_limit.size(); ++i)
    if (!(spec.velocity_limit[i] > 0.0))
      throw std::invalid_argument(field("velocity_limit") + " is " + number(spec.velocity_limit[i]) + " at joint " +
                                  std::to_string(i) + ", expected > 0 [rad/s] (inf for none)");
  if (spec.max_missed < 0)
    throw std::invalid_argument(field("max_missed") + " is " + std::to_string(spec.max_missed) +
                                ", expected >= 0 periods");
  if (!(spec.time_tolerance >= 0.0 && spec.time_tolerance < 0.5))
    throw std::invalid_argument(field("time_tolerance") + " is " + number(spec.time_tolerance) +
                                ", expected a fraction of a period in [0, 0.5) (0.25 by default)");
  if (spec.safe != SafeCommand::GRAVITY_HOLD && spec.safe != SafeCommand::ZERO)
    throw std::invalid_argument(field("safe") + " is " + std::to_string(static_cast<int>(spec.safe)) +
                                ", expected a SafeCommand (0 GRAVITY_HOLD, 1 ZERO)");
  const bool generated = spec.dynamics == RigidBodyTerms::GENERATED;
  if ((spec.controller.nominal->generated != nullptr) != generated)
    throw std::invalid_argument(field("dynamics") + " is " + (generated ? "generated" : "pinocchio") +
                                ", but the nominal model evaluates by the other dynamics: give the model's");
  return spec;
}

}  // namespace step_checks
}  // namespace nnsmc
