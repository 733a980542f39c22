// The closed loop: a run specification (immutable) executed in a per-run workspace into preallocated
// logs. Twin of simulation/python_engine.py (the same two modes, the same order of operations).
#pragma once

#include <cmath>
#include <limits>
#include <memory>
#include <type_traits>
#include <variant>
#include <vector>

#include "nnsmc/controllers/controller.hpp"
#include "nnsmc/controllers/controller_step.hpp"
#include "nnsmc/simulation/sampled_plant.hpp"
#include "nnsmc/simulation/simulator_spec.hpp"
#include "nnsmc/plant/actuators.hpp"
#include "nnsmc/plant/hydraulics/hydraulic_plant.hpp"
#include "nnsmc/plant/integrators.hpp"
#include "nnsmc/plant/measurement.hpp"
#include "nnsmc/plant/plant.hpp"
#include "nnsmc/plant/rosenbrock.hpp"

namespace nnsmc {


// The control instants k (0 < k < steps) at a break of a piecewise-polynomial reference, in order: the
// continuous-mode integrator restarts there (python_engine._reference_breaks).
inline std::vector<long> reference_breaks(const ReferenceSpec& reference, double dt, long steps) {
  std::vector<long> instants;
  if (const PiecewisePolynomialSpec* spline = std::get_if<PiecewisePolynomialSpec>(&reference))
    for (Eigen::Index i = 0; i < spline->breaks.size(); ++i) {
      const double b = spline->breaks[i];
      const double k = std::nearbyint(b / dt);
      if (std::abs(k * dt - b) <= 1e-9 * dt && k > 0 && k < static_cast<double>(steps))
        instants.push_back(static_cast<long>(k));
    }
  return instants;
}

// The controller step of a sampled run: the run's law and reference, and guards that never fire
// inside a run (no limits: the drive applies the plant's; no bounds; any gap), so the sampled loop
// takes the real-time step's order from nnsmc/controllers/controller_step.hpp and the run's own
// divergence check (record below) stays the judge. A non-finite state only makes the step send a
// safe command that the loop does not use (it holds the law's torque, which the step computes on
// every state) and skip the update, as the Python engine's loop does through its ControllerStep.
inline ControllerStepSpec sampled_step_spec(const RunSpec& spec) {
  ControllerStepSpec step;
  step.controller = spec.controller;
  step.reference = spec.reference;
  step.dt = spec.dt;
  step.limits.torque = Vector::Constant(spec.q0.size(), std::numeric_limits<double>::infinity());
  step.limits.limited = false;
  step.max_missed = std::numeric_limits<long>::max();
  step.adapt = spec.adapt;
  step.safe = SafeCommand::ZERO;
  step.dynamics = spec.dynamics;
  return step;
}

class Simulation {
 public:
  explicit Simulation(const RunSpec& spec, BatchProgress* progress = nullptr)
      : spec_(spec), progress_(progress), n_(static_cast<int>(spec.q0.size())), plant_(spec.plant),
        q_(spec.q0), v_(spec.v0), tau_(Vector::Zero(n_)), tau_cmd_(n_),
        ref_(n_), stage_ref_(n_), stage_tau_(n_), q_read_(n_), v_read_(n_), q_next_(n_),
        v_next_(n_), a0_(n_) {}

  RunOutput run() {
    const long rows = (spec_.steps + spec_.every - 1) / spec_.every;
    // The law, built once for the mode that runs it: the sampled mode's inside its controller step.
    if (std::holds_alternative<ContinuousDrive>(spec_.drive)) controller_ = std::make_unique<AnyController>(spec_.controller);
    else step_ = std::make_unique<ControllerStep>(sampled_step_spec(spec_));
    RunOutput out = sized_output(spec_, rows, step_ ? step_->gain_width() : (*controller_)->gain_width());
    std::visit([&](const auto& drive) { run_drive(out, rows, drive); }, spec_.drive);
    out.final_state = step_ ? step_->state() : controller_->final_state();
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
    if (spec_.measurement) {
      out.q_read.row(row) = q_read.transpose();
      out.v_read.row(row) = v_read.transpose();
    }
    if (out.gains.cols()) {
      if (step_) step_->log_gains(out.gains.row(row).data());
      else (*controller_)->log_gains(out.gains.row(row).data());
    }
    out.rows = row + 1;
    if (within(q_, spec_.position_limit) && within(v_, spec_.velocity_limit) &&
        within(tau_cmd_, spec_.torque_limit))
      return true;
    out.status = RunOutput::LEFT_LIMITS;
    return false;
  }

  void run_drive(RunOutput& out, long, const HydraulicDrive& drive) {
    HydraulicPlant bench(drive.bench, plant_, n_);
    sampled(out, bench, drive.substeps);
    out.hydraulic_state = bench.final_state();
  }

  void run_drive(RunOutput& out, long, const SampledTorqueDrive& drive) {
    TorqueSources sources(plant_, spec_.plant.actuators, n_);
    sampled(out, sources, drive.substeps);
  }

  // Only the integrator the run uses is built.
  void run_drive(RunOutput& out, long, const ContinuousDrive& drive) {
    std::visit(
        [&](const auto& method) {
          using Method = std::decay_t<decltype(method)>;
          if constexpr (std::is_same_v<Method, DormandPrinceSpec>) {
            DormandPrince45 integrator(method, n_);
            continuous(out, integrator);
          } else if constexpr (std::is_same_v<Method, Rosenbrock2Spec>) {
            Rosenbrock2 integrator(method, n_);
            continuous(out, integrator);
          } else {
            FixedStepRK4 integrator(method, n_);
            continuous(out, integrator);
          }
        },
        drive.integrator);
  }

  void reference_at(long k) { sample_reference(spec_.reference, static_cast<double>(k) * spec_.dt, ref_); }

  // Before period k: report the periods done since the last check, and whether to go on.
  bool proceed(RunOutput& out, long k) {
    if (progress_ == nullptr || k % BatchProgress::kCheckEvery != 0 || k == 0) return true;
    progress_->periods.fetch_add(BatchProgress::kCheckEvery, std::memory_order_relaxed);
    if (!progress_->cancelled.load(std::memory_order_relaxed)) return true;
    out.status = RunOutput::CANCELLED;
    return false;
  }

  // Zero-order hold: torque and one adaptation step per sample, by the controller step's command()
  // and adapt(); the plant (torque sources or the hydraulic bench) holds the law's command and
  // advances over the period, in SampledPlant's order.
  template <class Drive>
  void sampled(RunOutput& out, Drive& drive, int substeps) {
    ControllerStep& step = *step_;
    const double dt = spec_.dt;
    SampledPlant<Drive> plant(spec_, plant_, drive, substeps, q_, v_);
    plant.start();
    for (long k = 0; k < spec_.steps; ++k) {
      if (!proceed(out, k)) return;
      const double t = static_cast<double>(k) * dt;
      plant.measure(k);
      step.command(t, plant.q_read(), plant.v_read(), stage_tau_);  // reference, torque; its command: unused scratch
      tau_cmd_ = step.law_torque();
      tau_ = plant.hold(tau_cmd_);
      if (k % spec_.every == 0) {
        if (out.gains.cols()) step.log_gains(out.gains.row(k / spec_.every).data());
        if (!plant.record(out, k, tau_cmd_)) return;
      }
      step.adapt();  // the law's update unless the run is frozen (spec.adapt)
      if (!plant.advance(out, k)) return;
    }
  }

  // The control law inside the integrator, the weights held over each control interval.
  template <class Integrator>
  void continuous(RunOutput& out, Integrator& integrator) {
    constexpr bool dp45 = std::is_same_v<Integrator, DormandPrince45>;
    const double dt = spec_.dt;
    const ActuatorSpec& actuators = spec_.plant.actuators;
    size_t change = 0;
    auto closed_loop = [&](double t, const Vector& q, const Vector& v, Vector& a, const Vector* held) {
      sample_reference(spec_.reference, t, stage_ref_);
      (*controller_)->torque(t, q, v, stage_ref_, stage_tau_);
      if (actuators.limited) clip_torque(actuators, stage_tau_, stage_tau_);
      plant_.accel(q, v, stage_tau_, a, held);
    };
    auto explicit_loop = [&](double t, const Vector& q, const Vector& v, Vector& a) {
      closed_loop(t, q, v, a, nullptr);
    };
    // Where the integrator restarts: at the run's ends, where the payload changes, and at every
    // instant for a controller that adapts (its torque_jumps, unless frozen); DP45 with
    // restart = "at_jumps" steps across the other instants.
    const bool controller_jumps = spec_.adapt && (*controller_)->torque_jumps();
    const std::vector<long>& payload_steps = spec_.plant.changes.steps;
    const std::vector<long> break_steps = reference_breaks(spec_.reference, dt, spec_.steps);
    size_t next_change = 0, next_break = 0;
    auto restart_at = [&](long k) {
      while (next_change < payload_steps.size() && payload_steps[next_change] < k) ++next_change;
      while (next_break < break_steps.size() && break_steps[next_break] < k) ++next_break;
      const bool jump = k == 0 || k == spec_.steps || controller_jumps ||
                        (next_change < payload_steps.size() && payload_steps[next_change] == k) ||
                        (next_break < break_steps.size() && break_steps[next_break] == k);
      if constexpr (dp45) return integrator.restarts(jump);
      return true;
    };
    bool restart = true;
    long stop = 0;
    for (long k = 0; k < spec_.steps; ++k) {
      if (!proceed(out, k)) break;
      const double t = static_cast<double>(k) * dt;
      reference_at(k);
      change = plant_.load_payload_at_step(k, change);
      (*controller_)->torque(t, q_, v_, ref_, tau_cmd_);
      if (actuators.limited) clip_torque(actuators, tau_cmd_, tau_); else tau_ = tau_cmd_;
      if (k % spec_.every == 0 && !record(out, k, q_, v_)) break;
      if (stop <= k) {  // the next instant where the integrator restarts
        stop = k + 1;
        while (!restart_at(stop)) ++stop;
      }
      if (restart) plant_.accel(q_, v_, tau_, a0_);
      q_next_ = q_;
      v_next_ = v_;
      const double t_end = static_cast<double>(k + 1) * dt;
      if constexpr (dp45) {
        if (!integrator.advance(explicit_loop, t, t_end, q_next_, v_next_, a0_, restart,
                                static_cast<double>(stop) * dt, out.failure)) {
          out.status = RunOutput::STEP_FAILED;
          break;
        }
      } else if constexpr (std::is_same_v<Integrator, Rosenbrock2>) {
        if (!integrator.advance(closed_loop, t, t_end, q_next_, v_next_, a0_, plant_.mass(), out.failure)) {
          out.status = RunOutput::STEP_FAILED;
          break;
        }
      } else {
        integrator.advance(explicit_loop, t, t_end, q_next_, v_next_, a0_);
      }
      if (spec_.adapt) (*controller_)->update(t, q_, v_, ref_, tau_cmd_);
      q_ = q_next_;
      v_ = v_next_;
      restart = stop == k + 1;
    }
    out.stats = integrator.stats;
  }

  const RunSpec& spec_;
  BatchProgress* progress_;
  int n_;
  Plant plant_;
  std::unique_ptr<AnyController> controller_;  // the continuous mode's law
  std::unique_ptr<ControllerStep> step_;  // the sampled mode's (its own copy of the law)
  Vector q_, v_, tau_, tau_cmd_;
  ReferenceSample ref_, stage_ref_;
  Vector stage_tau_, q_read_, v_read_, q_next_, v_next_, a0_;
};

}  // namespace nnsmc
