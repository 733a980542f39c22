// The run specification's structs of the integrators (RK4, Dormand-Prince 5(4), ROS2) and their statistics,
// with their field lists: declarations only, read by the binding layer and the loop. The implementation is
// nnsmc/plant/integrators.hpp.
#pragma once

#include <cmath>
#include <variant>

#include "nnsmc/model/robot_model.hpp"

namespace nnsmc {

// Fixed-step RK4 (integrators.FixedStepRK4).
struct RK4Spec {
  double step = 0.0;  // [s], divides the control period
};
NNSMC_FIELDS(RK4Spec, step)

// The factors of the one step-size rule (plant/step_control.py's StepControlSpec), which the arm's
// DP45 and ROS2 (from their ErrorControlSpec) and the bench (StepSpec) use.
struct StepControlSpec {
  double safety = 0.9, min_factor = 0.2, max_factor = 10.0;
};
NNSMC_FIELDS(StepControlSpec, safety, min_factor, max_factor)

// The error-per-step control of the adaptive methods (integrators.ErrorControlledIntegrator).
struct ErrorControlSpec {
  double rtol = 1e-7, atol_q = 1e-9, atol_v = 1e-6;
  double first_step = 0.0;  // 0: the first interval's length
  double min_step = 1e-9, max_step = INFINITY;
  double safety = 0.9, min_factor = 0.2, max_factor = 10.0;
  int max_rejections = 50;
};
NNSMC_FIELDS(ErrorControlSpec, rtol, atol_q, atol_v, first_step, min_step, max_step, safety, min_factor, max_factor,
             max_rejections)

inline StepControlSpec step_control_of(const ErrorControlSpec& spec) {
  return StepControlSpec{spec.safety, spec.min_factor, spec.max_factor};
}

// Where Dormand-Prince restarts, named as dormand_prince.DormandPrinceRestart's members: at every
// control instant, or only where the closed loop jumps (stepping across the other instants).
enum class DormandPrinceRestart : int { EACH_INSTANT = 0, AT_JUMPS = 1 };

// Dormand-Prince 5(4) (dormand_prince.DormandPrince45).
struct DormandPrinceSpec {
  ErrorControlSpec control;
  DormandPrinceRestart restart = DormandPrinceRestart::AT_JUMPS;
};
NNSMC_FIELDS(DormandPrinceSpec, control, restart)

// The linearly implicit ROS2 (rosenbrock.Rosenbrock2).
struct Rosenbrock2Spec {
  ErrorControlSpec control;
  int jacobian_every = 10;  // control periods between Jacobian refreshes
};
NNSMC_FIELDS(Rosenbrock2Spec, control, jacobian_every)

// The continuous mode's integrator: a closed set, one alternative per method.
using IntegratorSpec = std::variant<DormandPrinceSpec, RK4Spec, Rosenbrock2Spec>;

struct IntegrationStats {
  long accepted = 0, rejected = 0, evaluations = 0;
  long restarts = 0;  // starts from a given state, each after one evaluation by the loop
  double smallest_step = INFINITY, largest_step = 0.0;
};
NNSMC_FIELDS(IntegrationStats, accepted, rejected, evaluations, restarts, smallest_step, largest_step)

// What the Dormand-Prince step-size control knew when it gave up (divergence_error's arguments).
struct StepFailure {
  double t = 0.0, tried = 0.0, h = 0.0, norm = 0.0;
  int rejections = 0;
  Vector y, ratio;
  RowMatrix stages;
};
NNSMC_FIELDS(StepFailure, t, tried, h, norm, rejections, y, ratio, stages)

}  // namespace nnsmc
