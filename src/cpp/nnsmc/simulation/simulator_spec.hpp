// The run specification's structs of a run and its output, with their field lists: declarations only, read
// by the binding layer and the loop. The implementation is nnsmc/simulation/simulator.hpp.
#pragma once

#include <atomic>
#include <optional>
#include <variant>
#include <vector>

#include "nnsmc/api.hpp"
#include "nnsmc/controllers/registry.hpp"
#include "nnsmc/plant/hydraulics/hydraulic_plant_spec.hpp"
#include "nnsmc/plant/integrators_spec.hpp"
#include "nnsmc/plant/measurement_spec.hpp"
#include "nnsmc/plant/plant_spec.hpp"
#include "nnsmc/trajectory/trajectory_spec.hpp"

namespace nnsmc {

// The run's drive, a closed set: the control law inside the integrator (continuous mode), or a
// zero-order hold on torque sources or on the hydraulic bench (sampled mode).
struct ContinuousDrive {
  IntegratorSpec integrator;
};
NNSMC_FIELDS(ContinuousDrive, integrator)

struct SampledTorqueDrive {
  int substeps = 1;  // RK4 steps per period (Plant.substeps_for, chosen in Python)
};
NNSMC_FIELDS(SampledTorqueDrive, substeps)

struct HydraulicDrive {
  HydraulicSpec bench;
  int substeps = 1;  // the bench's fixed RK4 substeps, else 1 (HydraulicPlant.substeps_for)
};
NNSMC_FIELDS(HydraulicDrive, bench, substeps)

using DriveSpec = std::variant<ContinuousDrive, SampledTorqueDrive, HydraulicDrive>;

struct RunSpec {
  PlantSpec plant;
  ControllerSpec controller;
  ReferenceSpec reference;
  Vector q0, v0;
  DriveSpec drive;
  double dt = 1e-3;  // control period [s]
  long steps = 0;    // control periods
  long every = 1;    // control periods per logged row
  std::optional<MeasurementSpec> measurement;  // the encoder model; none: the exact state
  double position_limit = 100.0, velocity_limit = 100.0, torque_limit = 1e4;
  bool adapt = true;
  RigidBodyTerms dynamics = RigidBodyTerms::PINOCCHIO;
};
NNSMC_FIELDS(RunSpec, plant, controller, reference, q0, v0, drive, dt, steps, every, measurement, position_limit,
             velocity_limit, torque_limit, adapt, dynamics)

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
NNSMC_API std::vector<RunOutput> simulate_batch(const std::vector<const RunSpec*>& specs, int threads,
                                      BatchProgress* progress = nullptr);

// The bare Pinocchio work of one closed-loop evaluation, two rnea and one aba, `evaluations` times.
NNSMC_API void pinocchio_work(const RobotModel& plant, const RobotModel& nominal, const Vector& q, const Vector& v,
                    const Vector& tau, long evaluations);

}  // namespace nnsmc
