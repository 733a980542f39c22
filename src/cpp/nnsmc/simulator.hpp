// The run specification's structs of a run and its output, with their field lists: declarations only, read
// by the binding layer and the loop. The implementation is nnsmc/simulation/simulator.hpp.
#pragma once

#include <atomic>
#include <optional>
#include <vector>

#include "controllers.hpp"
#include "hydraulics/plant.hpp"
#include "integrators.hpp"
#include "measurement.hpp"
#include "plant.hpp"
#include "trajectory.hpp"

namespace nnsmc {

struct RunSpec {
  PlantSpec plant;
  std::optional<HydraulicSpec> hydraulics;  // the hydraulic bench drives the joints (sampled mode)
  ControllerSpec controller;
  ReferenceSpec reference;
  Vector q0, v0;
  bool sampled = true;
  double dt = 1e-3;  // control period [s]
  long steps = 0;    // control periods
  long every = 1;    // control periods per logged row
  int substeps = 1;  // RK4 steps per period, sampled mode (Plant.substeps_for, chosen in Python)
  IntegratorSpec integrator;
  std::optional<MeasurementSpec> measurement;  // the encoder model; none: the exact state
  double position_limit = 100.0, velocity_limit = 100.0, torque_limit = 1e4;
  bool adapt = true;
};
NNSMC_FIELDS(RunSpec, plant, hydraulics, controller, reference, q0, v0, sampled, dt, steps, every, substeps, integrator,
             measurement, position_limit, velocity_limit, torque_limit, adapt)

struct RunOutput {
  enum Status { FINISHED = 0, LEFT_LIMITS = 1, STEP_FAILED = 2, CANCELLED = 3 };
  int status = FINISHED;
  long rows = 0;  // rows logged (all of them unless the run stopped early)
  RowMatrix q, v, tau, tau_cmd, q_read, v_read, gains;
  StepFailure failure;
  IntegrationStats stats;
  ControllerState final_state;  // the adapted state after the run
  double payload_mass = 0.0;  // the payload loaded at the end
  HydraulicLog hydraulics;    // the hydraulic signals, with a hydraulic plant
  HydraulicState hydraulic_state;  // the hydraulic plant's state at the end, with a hydraulic plant
};
NNSMC_FIELDS(RunOutput, status, rows, q, v, tau, tau_cmd, q_read, v_read, gains, failure, stats, final_state,
             payload_mass, hydraulics, hydraulic_state)

// A batch's progress, read and cancelled from another thread while the batch runs: every run adds
// its control periods as it goes, and stops (status CANCELLED) at its next check once `cancelled`
// is set. A run checks every kCheckEvery periods (a few milliseconds of work at most).
struct BatchProgress {
  static constexpr long kCheckEvery = 32;
  std::atomic<long> periods{0};
  std::atomic<bool> cancelled{false};
};

// Many runs on a pool of `threads` threads; each run has its own workspace (pinocchio::Data,
// integrator stages, weights, logs) over its shared, immutable specification and models.
std::vector<RunOutput> simulate_batch(const std::vector<const RunSpec*>& specs, int threads,
                                      BatchProgress* progress = nullptr);

// The bare Pinocchio work of one closed-loop evaluation, two rnea and one aba, `evaluations` times.
void pinocchio_work(const RobotModel& plant, const RobotModel& nominal, const Vector& q, const Vector& v,
                    const Vector& tau, long evaluations);

}  // namespace nnsmc
