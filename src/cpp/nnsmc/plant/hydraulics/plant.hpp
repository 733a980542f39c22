// The hydraulic plant: the rigid arm of plant.hpp driven by valve-controlled actuators, integrated
// by RK4 inside each control period. Twin of plant/hydraulics/plant.py (HydraulicPlant.terms,
// rhs, hold, advance, signals), in the same order of operations; the state vector is
// x = (q, v, p_a, p_b, x_v, x_v'), each block n long. The definitions are in plants.cpp.
#pragma once

#include "../../hydraulics/plant.hpp"
#include "../plant.hpp"

namespace nnsmc {

class HydraulicPlant {
 public:
  HydraulicPlant(const HydraulicSpec& spec, Plant& arm, int n);

  // HydraulicPlant.start: the state the Python side computed (chambers holding G(q0)), the play's
  // memory at the centre.
  void start() {
    x_ = spec_.initial_state;
    memory_.setZero();
  }

  // HydraulicPlant.hold: the command of the inner loops; the torque delivered now [N m]. The valves'
  // play operator samples its memory here.
  const Vector& hold(const Vector& tau_cmd, double);

  // HydraulicPlant.signals at the state and command of the last hold.
  void record(HydraulicLog& log, long row) const;

  // HydraulicPlant.advance: `substeps` RK4 steps over dt under the held command, the pressures
  // clamped to [p_t, p_s] after each; (q, v) in and out.
  void advance(double, Vector& q, Vector& v, double dt, int substeps);

  const Vector& state() const { return x_; }
  const Vector& command() const { return tau_ref_; }
  const Vector& memory() const { return memory_; }

 private:
  // HydraulicPlant.terms: everything but the accelerations at state x under command tau_ref.
  void terms(const Vector& x, const Vector& tau_ref);

  // HydraulicPlant.rhs: x' of the state x under the held command.
  void rhs(const Vector& x, Vector& xdot);

  const HydraulicSpec& spec_;
  Plant& arm_;
  int n_;
  Vector x_, tau_ref_, q_, v_, a_, y_, jacobian_, stop_, torque_, command_, rate_a_, rate_b_;
  Vector k1_, k2_, k3_, k4_, stage_;
  Vector memory_;  // HydraulicPlant.spool_memory: the play's output at the last hold, outside the state
};

}  // namespace nnsmc
