// The real-time controller step's records, with their field lists: declarations only, read by the
// binding layer and by a user's loop. The implementation is nnsmc/controllers/controller_step.hpp;
// the Python twin is nnsmc_pin/controllers/controller_step.py (the record ControllerStepSpec itself is
// nnsmc_pin/realtime/compiled_step.py's, since its ControllerSpec is the simulation's record).
#pragma once

#include "nnsmc/controllers/registry.hpp"
#include "nnsmc/plant/actuators_spec.hpp"
#include "nnsmc/trajectory/trajectory_spec.hpp"

namespace nnsmc {

// The torque a faulted step sends (the status says it was a fault): the nominal model's gravity at
// the last good measured q through the torque limit, or zero.
enum class SafeCommand : int { GRAVITY_HOLD = 0, ZERO = 1 };

struct ControllerStepSpec {
  ControllerSpec controller;  // as RunSpec.controller: the nominal model and the law
  ReferenceSpec reference;    // as RunSpec.reference
  double dt = 1e-3;           // the control period [s]
  ActuatorSpec limits;        // torque and rate limits applied in the step (plant/actuators.hpp apply_limits)
  // Input guards [rad, rad, rad/s], each empty or of size nv: empty checks finiteness only.
  Vector position_min, position_max, velocity_limit;
  // More periods than this since the last good step (missed or faulted ones alike): a TIME_JUMP fault.
  long max_missed = 20;
  // How far t - t_good may be from a whole number of periods, as a fraction of a period, in [0, 0.5).
  // t is the period grid's time k dt (the loop's, e.g. a frame's t), not a jittery sensor stamp.
  double time_tolerance = 0.25;
  bool adapt = true;     // run the law's update in adapt()
  SafeCommand safe = SafeCommand::GRAVITY_HOLD;
  RigidBodyTerms dynamics = RigidBodyTerms::PINOCCHIO;  // the nominal model's terms (checked against it)
};
NNSMC_FIELDS(ControllerStepSpec, controller, reference, dt, limits, position_min, position_max, velocity_limit,
             max_missed, time_tolerance, adapt, safe, dynamics)

// What one step did. OK and LATE sent the law's (limited) torque; the others are faults: the safe
// command was sent and the adapted state was not touched.
enum class StepStatus : int {
  OK = 0,
  LATE = 1,                  // on the period grid, after m - 1 >= 1 missed periods: one step, one update
  NON_FINITE_STATE = 2,      // q or v not finite
  OUT_OF_RANGE = 3,          // q outside [position_min, position_max] or |v| > velocity_limit
  NON_FINITE_REFERENCE = 4,  // the reference's sample at t not finite
  TIME_JUMP = 5,             // t off the grid, not after the last good step, or more than max_missed
                             // periods since it (a burst of faulted frames too); latched until resume(t)
  NON_FINITE_TORQUE = 6,     // the law's torque not finite
};
inline bool faulted(StepStatus s) { return s >= StepStatus::NON_FINITE_STATE; }

// Counts since construction (or reset_counters()): steps is every call of command(); each other
// field counts the steps that returned that status, missed_periods the periods skipped in all gaps.
struct StepCounters {
  long steps = 0, late = 0, missed_periods = 0, non_finite_state = 0, out_of_range = 0, non_finite_reference = 0,
       time_jump = 0, non_finite_torque = 0;
};
NNSMC_FIELDS(StepCounters, steps, late, missed_periods, non_finite_state, out_of_range, non_finite_reference,
             time_jump, non_finite_torque)

}  // namespace nnsmc
