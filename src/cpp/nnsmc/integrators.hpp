// The run specification's structs of the integrators (RK4, Dormand-Prince 5(4), ROS2) and their statistics,
// with their field lists: declarations only, read by the binding layer and the loop. The implementation is
// nnsmc/plant/integrators.hpp.
#pragma once

#include <cmath>
#include <string>

#include "model.hpp"

namespace nnsmc {

// StepControlSpec (plant/step_control.py): the factors of the one step-size rule, which the arm's
// DP45 and ROS2 (from IntegratorSpec's safety, min_factor, max_factor) and the bench (StepSpec) use.
struct StepControlSpec {
  double safety = 0.9, min_factor = 0.2, max_factor = 10.0;
};
NNSMC_FIELDS(StepControlSpec, safety, min_factor, max_factor)

struct IntegratorSpec {
  enum Method { DP45 = 0, RK4 = 1, ROS2 = 2 };
  std::string method = "dp45";  // the Python integrator's name: "dp45", "rk4" or "ros2"
  double step = 0.0;  // RK4 step [s]
  double rtol = 1e-7, atol_q = 1e-9, atol_v = 1e-6;
  double first_step = 0.0;  // 0: the first interval's length
  double min_step = 1e-9, max_step = INFINITY;
  double safety = 0.9, min_factor = 0.2, max_factor = 10.0;
  int max_rejections = 50;
  int jacobian_every = 10;  // ROS2: control periods between Jacobian refreshes
  std::string restart = "at_jumps";  // DP45: "at_jumps" or "each_instant" (dormand_prince.py)
};
NNSMC_FIELDS(IntegratorSpec, method, step, rtol, atol_q, atol_v, first_step, min_step, max_step, safety, min_factor,
             max_factor, max_rejections, jacobian_every, restart)

inline StepControlSpec step_control_of(const IntegratorSpec& spec) {
  return StepControlSpec{spec.safety, spec.min_factor, spec.max_factor};
}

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
