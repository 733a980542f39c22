// The hydraulic plant: the rigid arm of plant.hpp driven by valve-controlled actuators, integrated
// inside each control period by error-controlled Dormand-Prince steps (or fixed RK4 substeps). Twin
// of plant/hydraulics/plant.py (HydraulicPlant.terms, _rates, hold, advance, signals), in the same
// order of operations; the state is x = (q, v, c_a, c_b, x_v, x_v', p_s), each block n long but
// p_s, and the ledger (balances.py) integrates beside it. The definitions are in plants.cpp.
#pragma once

#include <array>

#include "nnsmc/plant/hydraulics/hydraulic_plant_spec.hpp"
#include "nnsmc/plant/integrators_spec.hpp"
#include "nnsmc/plant/hydraulics/inner_loop.hpp"
#include "nnsmc/plant/plant.hpp"

namespace nnsmc {

class HydraulicPlant {
 public:
  HydraulicPlant(const HydraulicSpec& spec, Plant& arm, int n);

  // HydraulicPlant.start: the state the Python side computed (chambers holding G(q0)), the ledger
  // at zero, the play's memory at the centre.
  void start();

  // HydraulicPlant.hold: the command of the inner loops; the torque delivered now [N m]. The valves'
  // play operator samples its memory here.
  const Vector& hold(const Vector& tau_cmd, double);

  // HydraulicPlant.signals at the state and command of the last hold.
  void record(HydraulicLog& log, long row) const;

  // HydraulicPlant.advance: over dt under the held command, (q, v) in and out. False, with
  // `failure` filled, where a period needs more than the spec's max_steps.
  bool advance(double t, Vector& q, Vector& v, double dt, int substeps, StepFailure& failure);

  const Vector& state() const { return x_; }
  const Vector& command() const { return tau_ref_; }
  const Vector& ledger() const { return ledger_; }
  const Vector& memory() const { return memory_; }

  // The sampled loop's command and integral (n each), its sample count and the carried step, for
  // HydraulicPlant.restore_loop.
  Vector loop_state() const {
    Vector out(2 * n_ + 2);
    out << loop_command_, loop_integral_, static_cast<double>(sample_), step_;
    return out;
  }

 private:
  // HydraulicPlant.terms: everything but the accelerations at state x under command tau_ref.
  void terms(const Vector& x, const Vector& tau_ref);

  // HydraulicPlant._rates: (x', ledger') of the combined vector z = (x, ledger).
  void rates(const Vector& z, Vector& zdot);

  // HydraulicPlant._error_controlled over an interval; `steps` counts the period's steps.
  bool error_controlled(double t0, double interval, int& steps, StepFailure& failure);

  // HydraulicPlant.kinematics into y_ and jacobian_, at the joint positions of x.
  void kinematics(const Vector& x);

  // Actuator i at x (after kinematics): its constants, velocity, volumes and pressures (volumes,
  // _pressures_in).
  ActuatorPoint point_of(const Vector& x, int i) const;

  // HydraulicPlant._sample_loop: one sample of the digital torque loop at the state z.
  void sample_loop(const Vector& z);

  // HydraulicPlant.loop_samples: the sampled loop's samples per control period (1 when continuous).
  int loop_samples(double dt) const;

  const HydraulicSpec& spec_;
  Plant& arm_;
  int n_, m_;  // joints, state entries (6 n + 1)
  Vector x_, ledger_, tau_ref_, q_, v_, a_, y_, jacobian_, stop_, torque_, command_, p_a_, p_b_;
  Vector rate_a_, rate_b_, ledger_rate_;
  double supply_rate_ = 0.0, step_ = 0.0;
  Vector z_, stage_, next_, error_;
  std::array<Vector, 7> k_;
  Vector memory_;  // HydraulicPlant.spool_memory: the play's output at the last hold, outside the state
  Vector loop_command_, loop_integral_;  // the sampled loop's held command and PI integral
  long sample_ = 0;                      // the sampled loop's sample counter (sensor_noise)
};

}  // namespace nnsmc
