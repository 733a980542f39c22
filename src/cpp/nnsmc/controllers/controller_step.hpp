// The real-time controller step: one control law with its own copy of the specification, its
// reference, its limits and its input guards, stepped once per control period from a user's loop
// (a ros2_control plugin, a vendor's 1 kHz callback, nnsmc-pin's loop runner). Twin of
// nnsmc_pin/controllers/controller_step.py, which is its specification. A controller-level
// concept, below the simulation (whose sampled loop steps its law through it): the definitions are
// in src/cpp/controllers.cpp, the laws' unit.
//
// The order of one period is the simulator's sampled loop's (simulation/simulator.hpp): the clock
// check, the reference at t, the guards on q, v and the reference, the law's torque, the guard on
// the torque, the limits (the rate limit from the last command sent, then the torque limit), and in
// adapt() the law's update with the law's own torque. step(), command(), adapt(), resume() and
// send_safe() are noexcept and allocate nothing (the vectors are sized in the constructor); the
// constructor, state() and restore() allocate, and the constructor and restore() may throw.
#pragma once

#include <memory>

#include "nnsmc/api.hpp"
#include "nnsmc/controllers/controller_step_spec.hpp"

namespace nnsmc {

class Dynamics;  // nnsmc/model/dynamics.hpp: the nominal model's gravity for the safe command

class NNSMC_API ControllerStep {
 public:
  // Copies `spec` (the law refers to the copy) and checks it: std::invalid_argument naming the
  // field and the value. Not real-time (it allocates).
  explicit ControllerStep(const ControllerStepSpec& spec);
  ~ControllerStep();
  // The law holds a reference into spec_: neither copyable nor movable (hold it by unique_ptr).
  ControllerStep(const ControllerStep&) = delete;
  ControllerStep& operator=(const ControllerStep&) = delete;
  ControllerStep(ControllerStep&&) = delete;
  ControllerStep& operator=(ControllerStep&&) = delete;

  // One period: command() then adapt(). q, v of size nv [rad, rad/s]; tau of size nv [N m] receives
  // the command to send (the safe command on a fault).
  StepStatus step(double t, Eigen::Ref<const Vector> q, Eigen::Ref<const Vector> v, Eigen::Ref<Vector> tau) noexcept;
  // The first half: clock, reference, guards, law torque, limits. A faulted command writes the safe
  // command and leaves nothing for adapt().
  StepStatus command(double t, Eigen::Ref<const Vector> q, Eigen::Ref<const Vector> v,
                     Eigen::Ref<Vector> tau) noexcept;
  // The second half: the law's update for the last non-faulted command (once; a no-op otherwise or
  // with spec.adapt false).
  void adapt() noexcept;
  // Clear a latched TIME_JUMP: the next step at t is taken as on time (one period after the last).
  void resume(double t) noexcept;
  // Write the safe command into tau (size nv; a tau of another size is left alone) and make it the
  // last command sent: for a loop that latched its own safe state. Public: a loop outside the step
  // calls it.
  void send_safe(Eigen::Ref<Vector> tau) noexcept;

  const Vector& law_torque() const { return tau_law_; }  // the law's torque before the limits (tau_cmd)
  const Vector& command_sent() const { return tau_sent_; }  // the last command written to tau
  const ReferenceSample& reference() const { return ref_; }  // the reference at the last step's t
  StepStatus status() const { return status_; }              // the last command()'s status
  bool latched() const { return latched_; }                  // a TIME_JUMP holds until resume()
  const StepCounters& counters() const { return counters_; }
  void reset_counters() noexcept { counters_ = StepCounters{}; }
  const ControllerStepSpec& spec() const { return spec_; }

  // The adapted state (monostate for a fixed-gain law), as RunOutput.final_state, and its warm
  // start: restore() throws std::invalid_argument for another law's state, wrong sizes, or values
  // the law cannot hold (outside its bounds), naming the value and the bound. Not real-time.
  ControllerState state() const;
  void restore(const ControllerState& state);

  int nv() const { return n_; }
  int gain_width() const;              // the width of one row of adapted gains
  void log_gains(double* row) const;   // that row (the simulator's log)

 private:
  bool clock_ok(double t) noexcept;       // sets gap_ or the TIME_JUMP latch
  StepStatus guard() const noexcept;      // q_, v_ and ref_

  const ControllerStepSpec spec_;
  int n_;
  AnyController controller_;             // built on spec_.controller
  std::unique_ptr<Dynamics> nominal_;   // gravity of the safe command
  Vector q_, v_, tau_law_, tau_sent_, q_good_;
  ReferenceSample ref_;
  double t_ = 0.0, t_good_ = 0.0;  // this step's t, the last good step's t [s]
  long gap_ = 1;                   // periods since the last good step (1: on time)
  bool started_ = false, have_good_ = false, latched_ = false, pending_ = false;
  StepStatus status_ = StepStatus::OK;
  StepCounters counters_;
};

}  // namespace nnsmc
