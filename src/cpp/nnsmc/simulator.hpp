// The closed loop: a run specification (immutable) executed in a per-run workspace into preallocated
// logs. Twin of simulation/simulator.py (the same two modes, the same order of operations).
#pragma once

#include <atomic>
#include <exception>
#include <memory>
#include <stdexcept>
#include <thread>
#include <vector>

#include "adaptive_smc.hpp"
#include "hydraulics/plant.hpp"
#include "integrators.hpp"
#include "measurement.hpp"
#include "nnsmc.hpp"
#include "pd.hpp"
#include "plant.hpp"
#include "trajectory.hpp"
#include "rosenbrock.hpp"
#include "slotine_li.hpp"
#include "smc.hpp"

namespace nnsmc {

struct ControllerSpec {
  enum Kind { PD_LAW = 0, SMC_LAW = 1, NNSMC_LAW = 2, ASMC_LAW = 3, SLOTINE_LI_LAW = 4 };
  int kind = PD_LAW;
  ModelHandle nominal;
  PDSpec pd;
  SMCSpec smc;
  NNSMCSpec nnsmc;
  AdaptiveSMCSpec asmc;
  SlotineLiSpec slotine_li;
};

struct RunSpec {
  PlantSpec plant;
  HydraulicSpec hydraulics;  // enabled: the hydraulic bench drives the joints (sampled mode)
  ControllerSpec controller;
  ReferenceSpec reference;
  Vector q0, v0;
  bool sampled = true;
  double dt = 1e-3;  // control period [s]
  long steps = 0;    // control periods
  long every = 1;    // control periods per logged row
  int substeps = 1;  // RK4 steps per period, sampled mode (Plant.substeps_for, chosen in Python)
  IntegratorSpec integrator;
  MeasurementSpec measurement;
  double position_limit = 100.0, velocity_limit = 100.0, torque_limit = 1e4;
  bool adapt = true;
};

struct RunOutput {
  enum Status { FINISHED = 0, LEFT_LIMITS = 1, STEP_FAILED = 2 };
  int status = FINISHED;
  long rows = 0;  // rows logged (all of them unless the run stopped early)
  RowMatrix q, v, tau, tau_cmd, q_read, v_read, gains;
  StepFailure failure;
  IntegrationStats stats;
  Vector final_state;
  double payload_mass = 0.0;  // the payload loaded at the end
  HydraulicLog hydraulics;    // the hydraulic signals, with a hydraulic plant
  Vector plant_state;         // the hydraulic plant's final state
  Vector plant_command;       // and the torque command it holds
};

inline std::unique_ptr<Controller> make_controller(const ControllerSpec& spec) {
  switch (spec.kind) {
    case ControllerSpec::PD_LAW: return std::make_unique<PD>(spec.pd, spec.nominal);
    case ControllerSpec::SMC_LAW: return std::make_unique<SMC>(spec.smc, spec.nominal);
    case ControllerSpec::NNSMC_LAW: return std::make_unique<NNSMC>(spec.nnsmc, spec.nominal);
    case ControllerSpec::ASMC_LAW: return std::make_unique<AdaptiveSMC>(spec.asmc, spec.nominal);
    case ControllerSpec::SLOTINE_LI_LAW: return std::make_unique<SlotineLi>(spec.slotine_li, spec.nominal);
  }
  throw std::invalid_argument("unknown controller kind");
}

// Within the limits, and finite (NaN fails every comparison).
inline bool within(const Vector& x, double bound) {
  for (Eigen::Index i = 0; i < x.size(); ++i)
    if (!(std::abs(x[i]) <= bound)) return false;
  return true;
}

inline void check_spec(const RunSpec& spec) {
  const Eigen::Index n = spec.q0.size();
  if (!spec.controller.nominal || !spec.plant.robot)
    throw std::invalid_argument("run specification without a nominal model or a plant model");
  if (spec.controller.nominal->nv() != n || spec.v0.size() != n || spec.reference.dof() != n)
    throw std::invalid_argument("run specification: sizes of q0, v0, the reference and the model differ");
  check_reference(spec.reference, n);
  const PlantSpec& plant = spec.plant;
  if (plant.robot->nv() != n) throw std::invalid_argument("plant model of another size");
  if (plant.payload_joint < 0 || plant.payload_joint >= plant.robot->model.njoints)
    throw std::invalid_argument("payload joint out of range");
  if (plant.change_steps.empty() || plant.change_steps.size() != plant.change_masses.size() ||
      plant.change_steps[0] != 0)
    throw std::invalid_argument("payload changes: one mass per change, the first at period 0");
  if (plant.actuators.torque.size() != n || (plant.actuators.rate.size() && plant.actuators.rate.size() != n))
    throw std::invalid_argument("actuator limits: one per joint");
  if (spec.steps < 1 || spec.every < 1 || spec.substeps < 1 || !(spec.dt > 0.0))
    throw std::invalid_argument("run specification: steps, every, substeps and dt must be positive");
  const HydraulicSpec& h = spec.hydraulics;
  if (h.enabled) {
    if (!spec.sampled) throw std::invalid_argument("the hydraulic plant runs in the sampled mode only");
    if (h.initial_state.size() != 6 * n) throw std::invalid_argument("hydraulic initial state: 6 nv numbers");
    for (const Vector* x : {&h.area_a, &h.area_b, &h.dead_volume, &h.leakage, &h.travel_low, &h.travel_high,
                            &h.stop_low, &h.stop_high, &h.stop_stiffness, &h.stop_damping})
      if (x->size() != n) throw std::invalid_argument("hydraulic actuators: one value per joint");
    for (int joint : h.cylinders)
      if (joint < 0 || joint >= n) throw std::invalid_argument("hydraulic cylinder joint out of range");
  }
  const MeasurementSpec& m = spec.measurement;
  for (const RowMatrix* noise : {&m.position_noise, &m.velocity_noise})
    if (noise->size() && (noise->rows() < spec.steps || noise->cols() != n))
      throw std::invalid_argument("measurement noise table: one row of nv samples per control period");
  if (spec.controller.kind == ControllerSpec::NNSMC_LAW) {
    const NNSMCSpec& w = spec.controller.nnsmc;
    const RowMatrix* blocks[] = {&w.weights, &w.adaptation.lower, &w.adaptation.upper,
                                 w.adaptation.normalized ? &w.adaptation.max_step : &w.adaptation.learning_rates};
    for (const RowMatrix* block : blocks)
      if (block->rows() != 5 || block->cols() != n)
        throw std::invalid_argument("NNSMC weights, box and rates must have shape (5, nv)");
  }
}

class Simulation {
 public:
  explicit Simulation(const RunSpec& spec)
      : spec_(spec), n_(static_cast<int>(spec.q0.size())), plant_(spec.plant),
        controller_(make_controller(spec.controller)), q_(spec.q0), v_(spec.v0), tau_(Vector::Zero(n_)), tau_cmd_(n_),
        ref_(n_), stage_ref_(n_), stage_tau_(n_), q_read_(n_), v_read_(n_), q_next_(n_),
        v_next_(n_), a0_(n_) {}

  RunOutput run() {
    RunOutput out;
    const long rows = (spec_.steps + spec_.every - 1) / spec_.every;
    out.q.resize(rows, n_);
    out.v.resize(rows, n_);
    out.tau.resize(rows, n_);
    out.tau_cmd.resize(rows, n_);
    out.gains.resize(rows, controller_->gain_width());
    if (spec_.measurement.enabled) {
      out.q_read.resize(rows, n_);
      out.v_read.resize(rows, n_);
    }
    if (spec_.hydraulics.enabled) {
      HydraulicPlant bench(spec_.hydraulics, plant_, n_);
      out.hydraulics.resize(rows, n_);
      sampled(out, bench);
      out.plant_state = bench.state();
      out.plant_command = bench.command();
    } else if (spec_.sampled) {
      TorqueSources sources(plant_, spec_.plant.actuators, n_);
      sampled(out, sources);
    } else {
      continuous(out);
    }
    out.final_state = controller_->final_state();
    out.payload_mass = plant_.mass();
    return out;
  }

 private:
  // Log row k / every; false if it left the limits (the run then stops: Python's check reports
  // the first such row from the log).
  bool record(RunOutput& out, long k, const Vector& q_read, const Vector& v_read) {
    const long row = k / spec_.every;
    out.q.row(row) = q_.transpose();
    out.v.row(row) = v_.transpose();
    out.tau.row(row) = tau_.transpose();
    out.tau_cmd.row(row) = tau_cmd_.transpose();
    if (spec_.measurement.enabled) {
      out.q_read.row(row) = q_read.transpose();
      out.v_read.row(row) = v_read.transpose();
    }
    if (out.gains.cols()) controller_->log_gains(out.gains.row(row).data());
    out.rows = row + 1;
    if (within(q_, spec_.position_limit) && within(v_, spec_.velocity_limit) &&
        within(tau_cmd_, spec_.torque_limit))
      return true;
    out.status = RunOutput::LEFT_LIMITS;
    return false;
  }

  void reference_at(long k) { sample_reference(spec_.reference, static_cast<double>(k) * spec_.dt, ref_); }

  // Zero-order hold: torque and one adaptation step per sample; the plant (torque sources or the
  // hydraulic bench) holds the command and advances over the period.
  template <class Drive>
  void sampled(RunOutput& out, Drive& drive) {
    const double dt = spec_.dt;
    Sensor sensor(spec_.measurement, dt, n_);
    size_t change = plant_.load_payload_at_step(0, 0);
    drive.start();
    for (long k = 0; k < spec_.steps; ++k) {
      const double t = static_cast<double>(k) * dt;
      reference_at(k);
      const Vector* q_read = &q_;
      const Vector* v_read = &v_;
      if (spec_.measurement.enabled) {
        sensor.measure(k, q_, q_read_, v_read_);
        q_read = &q_read_;
        v_read = &v_read_;
      }
      controller_->torque(t, *q_read, *v_read, ref_, tau_cmd_);
      tau_ = drive.hold(tau_cmd_, dt);
      if (k % spec_.every == 0) {
        drive.record(out.hydraulics, k / spec_.every);
        if (!record(out, k, *q_read, *v_read)) return;
      }
      if (spec_.adapt) controller_->update(t, *q_read, *v_read, ref_, tau_cmd_);
      change = plant_.load_payload_at_step(k, change);
      drive.advance(t, q_, v_, dt, spec_.substeps);
    }
  }

  // The control law inside the integrator, the weights held over each control interval.
  void continuous(RunOutput& out) {
    const double dt = spec_.dt;
    const IntegratorSpec& method = spec_.integrator;
    DormandPrince45 dp45(method, n_);
    Rosenbrock2 ros2(method, n_);
    FixedStepRK4 rk4(method, n_);
    const ActuatorSpec& actuators = spec_.plant.actuators;
    size_t change = 0;
    auto closed_loop = [&](double t, const Vector& q, const Vector& v, Vector& a, const Vector* held) {
      sample_reference(spec_.reference, t, stage_ref_);
      controller_->torque(t, q, v, stage_ref_, stage_tau_);
      if (actuators.limited) clip_torque(actuators, stage_tau_, stage_tau_);
      plant_.accel(q, v, stage_tau_, a, held);
    };
    auto explicit_loop = [&](double t, const Vector& q, const Vector& v, Vector& a) {
      closed_loop(t, q, v, a, nullptr);
    };
    for (long k = 0; k < spec_.steps; ++k) {
      const double t = static_cast<double>(k) * dt;
      reference_at(k);
      change = plant_.load_payload_at_step(k, change);
      controller_->torque(t, q_, v_, ref_, tau_cmd_);
      if (actuators.limited) clip_torque(actuators, tau_cmd_, tau_); else tau_ = tau_cmd_;
      if (k % spec_.every == 0 && !record(out, k, q_, v_)) break;
      plant_.accel(q_, v_, tau_, a0_);
      q_next_ = q_;
      v_next_ = v_;
      const double t_end = static_cast<double>(k + 1) * dt;
      if (method.method == IntegratorSpec::DP45) {
        if (!dp45.advance(explicit_loop, t, t_end, q_next_, v_next_, a0_, out.failure)) {
          out.status = RunOutput::STEP_FAILED;
          break;
        }
      } else if (method.method == IntegratorSpec::ROS2) {
        if (!ros2.advance(closed_loop, t, t_end, q_next_, v_next_, a0_, plant_.mass(), out.failure)) {
          out.status = RunOutput::STEP_FAILED;
          break;
        }
      } else {
        rk4.advance(explicit_loop, t, t_end, q_next_, v_next_, a0_);
      }
      if (spec_.adapt) controller_->update(t, q_, v_, ref_, tau_cmd_);
      q_ = q_next_;
      v_ = v_next_;
    }
    out.stats = method.method == IntegratorSpec::ROS2 ? ros2.stats
                : method.method == IntegratorSpec::RK4  ? rk4.stats
                                                        : dp45.stats;
  }

  const RunSpec& spec_;
  int n_;
  Plant plant_;
  std::unique_ptr<Controller> controller_;
  Vector q_, v_, tau_, tau_cmd_;
  ReferenceSample ref_, stage_ref_;
  Vector stage_tau_, q_read_, v_read_, q_next_, v_next_, a0_;
};

inline RunOutput simulate(const RunSpec& spec) {
  check_spec(spec);
  return Simulation(spec).run();
}

// Many runs on a pool of `threads` threads; each run has its own workspace (pinocchio::Data,
// integrator stages, weights, logs) over its shared, immutable specification and models.
inline std::vector<RunOutput> simulate_batch(const std::vector<const RunSpec*>& specs, int threads) {
  for (const RunSpec* spec : specs) check_spec(*spec);
  std::vector<RunOutput> outputs(specs.size());
  std::vector<std::exception_ptr> errors(specs.size());
  std::atomic<size_t> next{0};
  auto worker = [&]() {
    for (size_t i = next++; i < specs.size(); i = next++) {
      try {
        outputs[i] = Simulation(*specs[i]).run();
      } catch (...) {
        errors[i] = std::current_exception();
      }
    }
  };
  const int count = std::max(1, std::min<int>(threads, static_cast<int>(specs.size())));
  std::vector<std::thread> pool;
  for (int i = 1; i < count; ++i) pool.emplace_back(worker);
  worker();
  for (auto& thread : pool) thread.join();
  for (const auto& error : errors)
    if (error) std::rethrow_exception(error);
  return outputs;
}

}  // namespace nnsmc
