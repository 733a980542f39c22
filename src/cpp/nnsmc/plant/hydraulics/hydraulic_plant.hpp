// The hydraulic plant: the rigid arm of plant.hpp driven by valve-controlled actuators, integrated
// inside each control period by error-controlled Dormand-Prince steps (or fixed RK4 substeps)
// through the one stepper of ../integrators.hpp. Twin of plant/hydraulics/plant.py and its concepts
// (rates.py: terms, rates; stepping.py: advance_period; sampled_loop.py; signals.py), in the same
// order of operations; the state is x = (q, v, c_a, c_b, x_v, x_v', p_s), each block n long but
// p_s, and the ledger (balances.py) integrates beside it. The definitions are in plants.cpp
// and hydraulic_stepping.cpp (the integration).
#pragma once

#include <array>

#include "nnsmc/api.hpp"
#include "nnsmc/plant/hydraulics/hydraulic_plant_spec.hpp"
#include "nnsmc/plant/hydraulics/inner_loop.hpp"
#include "nnsmc/plant/integrators.hpp"
#include "nnsmc/plant/kink_location.hpp"
#include "nnsmc/plant/integrators_spec.hpp"
#include "nnsmc/plant/plant.hpp"

namespace nnsmc {

class NNSMC_API HydraulicPlant {
 public:
  HydraulicPlant(const HydraulicSpec& spec, Plant& arm, int n);

  // HydraulicPlant.start: the state the Python side computed (chambers holding G(q0)), the ledger
  // at zero, the play's memory at the centre.
  void start();

  // HydraulicPlant.hold: the command of the inner loops; the torque delivered now [N m]. The valves'
  // play operator samples its memory here.
  const Vector& hold(const Vector& tau_cmd, double);

  // HydraulicPlant.hold_safe: the safe command for one period in place of hold, in every inner-loop mode:
  // the valve commands zero and the play's memory centred, so the spools settle at the centre and only
  // leakage flows; the torque delivered now [N m]. The next hold ends it.
  const Vector& hold_safe();
  bool safe() const { return safe_; }

  // The chambers' pressures at the current state [Pa] gauge (HydraulicPlant.pressures).
  void pressures(Vector& p_a, Vector& p_b);

  // HydraulicPlant.signals at the state and command of the last hold.
  void record(HydraulicLog& log, long row) const;

  // HydraulicPlant.advance (stepping.advance_period): over dt under the held command, (q, v) in and out. False, with
  // `failure` filled, where a period needs more than the spec's max_steps.
  bool advance(double t, Vector& q, Vector& v, double dt, int substeps, StepFailure& failure);

  // HydraulicPlant.final_state: what restore_state takes back in Python, by name.
  HydraulicState final_state() const {
    return HydraulicState{x_, ledger_, tau_ref_, memory_, loop_command_, loop_integral_, sample_, step_};
  }

 private:
  // rates.terms: everything but the accelerations at state x under the held command tau_ref_.
  void terms(const Vector& x);

  // rates.rates: (x', ledger') of the combined vector z = (x, ledger).
  void rates(const Vector& z, Vector& zdot);

  // stepping.advance_period's error-controlled steps over an interval of the held rates; `steps` and `located`
  // count the period's steps and located kinks. A step over a kink is replaced by one to just before it and a
  // short one across it (kink_bracket and KinkPlan of ../kink_location.hpp, the switches below).
  bool error_controlled(Rate rate, double t0, double interval, int& steps, int& located, StepFailure& failure);

  // kinks.switching_values: the bench's switching functions at the state x (its first m entries)
  // under the held command, 22 n + 2 of them, grouped by function, one entry per joint in a group.
  void switches(const Vector& x, Vector& g);

  // rates.held_command: the valve command of actuator i at a point of the period.
  double held_command(const ActuatorPoint& point, int i) const;

  // parts.kinematics into y_ and jacobian_, at the joint positions of x.
  void kinematics(const Vector& x);

  // Actuator i at x (after kinematics): its constants, velocity, volumes and pressures (parts.volumes,
  // parts.pressures_in).
  ActuatorPoint point_of(const Vector& x, int i) const;

  // sampled_loop.sample_loop: one sample of the digital torque loop at the state z.
  void sample_loop(const Vector& z);

  // sampled_loop.loop_samples: the sampled loop's samples per control period (1 when continuous).
  int loop_samples(double dt) const;

  const HydraulicSpec& spec_;
  Plant& arm_;
  int n_, m_;  // joints, state entries (6 n + 1)
  Vector x_, ledger_, tau_ref_, q_, v_, a_, y_, jacobian_, stop_, torque_, command_, p_a_, p_b_;
  Vector rate_a_, rate_b_, ledger_rate_;
  double supply_rate_ = 0.0, step_ = 0.0;
  Vector z_;          // (x, ledger), what the steps integrate
  RK4 rk4_;           // the fixed substeps
  DP45Stages dp45_;   // the error-controlled steps, under the one step-size rule
  Vector ratio_;
  StepControl control_;
  Vector g0_, g1_, g_, x_stage_;  // the switching functions at a step's start, end and inside; a state inside
  RowMatrix dense_;                // the dense output of a step over a kink (its first m entries)
  Vector memory_;  // HydraulicPlant.spool_memory: the play's output at the last hold, outside the state
  Vector loop_command_, loop_integral_;  // the sampled loop's held command and PI integral
  long sample_ = 0;                      // the sampled loop's sample counter (sensor_noise)
  bool safe_ = false;                    // the safe command held (hold_safe) instead of the inner loop's
};

}  // namespace nnsmc
