// The hydraulic plant: the rigid arm of plant.hpp driven by valve-controlled actuators, integrated
// by RK4 inside each control period. Twin of plant/hydraulics/plant.py (HydraulicPlant.terms,
// rhs, hold, advance, signals), in the same order of operations; the state vector is
// x = (q, v, p_a, p_b, x_v, x_v'), each block n long.
#pragma once

#include <algorithm>
#include <cmath>
#include <vector>

#include "../plant.hpp"
#include "chamber.hpp"
#include "cylinder_actuator.hpp"
#include "end_stop.hpp"
#include "inner_loop.hpp"
#include "servo_valve.hpp"

namespace nnsmc {

// The actuators' constants over the joints, each one value per joint [SI] (ActuatorArrays of
// hydraulics/plant.py): areas (A_a, A_b), dead volumes, cross-port leakage, travel and end stops.
struct ActuatorArrays {
  Vector area_a, area_b, dead_volume, leakage, travel_low, travel_high;
  Vector stop_low, stop_high, stop_stiffness, stop_damping;
  std::vector<int> cylinders;  // joints driven by the cylinder; the others are rotary drives
};
NNSMC_FIELDS(ActuatorArrays, area_a, area_b, dead_volume, leakage, travel_low, travel_high, stop_low, stop_high,
             stop_stiffness, stop_damping, cylinders)

struct HydraulicSpec {
  FluidSpec fluid;
  ValveSpec valve;
  InnerLoopSpec inner_loop;
  CylinderSpec cylinder;
  ActuatorArrays arrays;
  Vector initial_state;  // the state HydraulicPlant.start gives, computed in Python (6 n)
};
NNSMC_FIELDS(HydraulicSpec, fluid, valve, inner_loop, cylinder, arrays, initial_state)

// The run's log of the hydraulic signals (HydraulicPlant.signals), one row per logged sample.
struct HydraulicLog {
  RowMatrix p_a, p_b, spool, valve_command, stop_torque, valve_saturated;

  void resize(long rows, int n) {
    for (RowMatrix* m : {&p_a, &p_b, &spool, &valve_command, &stop_torque, &valve_saturated}) m->resize(rows, n);
  }
};
NNSMC_FIELDS(HydraulicLog, p_a, p_b, spool, valve_command, stop_torque, valve_saturated)

class HydraulicPlant {
 public:
  HydraulicPlant(const HydraulicSpec& spec, Plant& arm, int n)
      : spec_(spec), arm_(arm), n_(n), x_(6 * n), tau_ref_(n), q_(n), v_(n), a_(n), y_(n), jacobian_(n), stop_(n),
        torque_(n), command_(n), rate_a_(n), rate_b_(n), k1_(6 * n),
        k2_(6 * n), k3_(6 * n), k4_(6 * n), stage_(6 * n) {}

  // HydraulicPlant.start: the state the Python side computed (chambers holding G(q0)).
  void start() { x_ = spec_.initial_state; }

  // HydraulicPlant.hold: the command of the inner loops; the torque delivered now [N m].
  const Vector& hold(const Vector& tau_cmd, double) {
    tau_ref_ = tau_cmd;
    terms(x_, tau_ref_);
    return torque_;
  }

  // HydraulicPlant.signals at the state and command of the last hold.
  void record(HydraulicLog& log, long row) const {
    log.p_a.row(row) = x_.segment(2 * n_, n_).transpose();
    log.p_b.row(row) = x_.segment(3 * n_, n_).transpose();
    log.spool.row(row) = x_.segment(4 * n_, n_).transpose();
    log.valve_command.row(row) = command_.transpose();
    log.stop_torque.row(row) = (jacobian_.array() * stop_.array()).transpose();
    for (int i = 0; i < n_; ++i) log.valve_saturated(row, i) = std::abs(command_[i]) >= 1.0 ? 1.0 : 0.0;
  }

  // HydraulicPlant.advance: `substeps` RK4 steps over dt under the held command, the pressures
  // clamped to [p_t, p_s] after each; (q, v) in and out.
  void advance(double, Vector& q, Vector& v, double dt, int substeps) {
    x_.head(n_) = q;
    x_.segment(n_, n_) = v;
    const double h = dt / substeps;
    for (int s = 0; s < substeps; ++s) {
      rhs(x_, k1_);
      stage_ = x_ + (0.5 * h) * k1_;
      rhs(stage_, k2_);
      stage_ = x_ + (0.5 * h) * k2_;
      rhs(stage_, k3_);
      stage_ = x_ + h * k3_;
      rhs(stage_, k4_);
      x_ = x_ + (h / 6.0) * (k1_ + 2.0 * k2_ + 2.0 * k3_ + k4_);
      const double low = spec_.fluid.tank_pressure, high = spec_.fluid.supply_pressure;
      for (int i = 2 * n_; i < 4 * n_; ++i) x_[i] = std::min(std::max(x_[i], low), high);
    }
    q = x_.head(n_);
    v = x_.segment(n_, n_);
  }

  const Vector& state() const { return x_; }
  const Vector& command() const { return tau_ref_; }

 private:
  // HydraulicPlant.terms: everything but the accelerations at state x under command tau_ref.
  void terms(const Vector& x, const Vector& tau_ref) {
    const ActuatorArrays& s = spec_.arrays;
    const double ps = spec_.fluid.supply_pressure, pt = spec_.fluid.tank_pressure, beta = spec_.fluid.bulk_modulus;
    for (int i = 0; i < n_; ++i) {
      y_[i] = x[i];
      jacobian_[i] = 1.0;
    }
    for (int joint : s.cylinders) cylinder_kinematics(spec_.cylinder, x[joint], y_[joint], jacobian_[joint]);
    for (int i = 0; i < n_; ++i) {
      const double p_a = x[2 * n_ + i], p_b = x[3 * n_ + i], a_a = s.area_a[i], a_b = s.area_b[i];
      const double dead = s.dead_volume[i];
      ActuatorPoint point{a_a, a_b, s.leakage[i], jacobian_[i], jacobian_[i] * x[n_ + i], p_a, p_b, 0.0, 0.0};
      // floor at half the dead volume: only a run deep inside a stop gets there
      point.volume_a = std::max(dead + a_a * (y_[i] - s.travel_low[i]), 0.5 * dead);
      point.volume_b = std::max(dead + a_b * (s.travel_high[i] - y_[i]), 0.5 * dead);
      stop_[i] = end_stop_force(y_[i], point.ydot, s.stop_low[i], s.stop_high[i], s.stop_stiffness[i],
                                s.stop_damping[i]);
      torque_[i] = jacobian_[i] * (a_a * p_a - a_b * p_b + stop_[i]);  // eq. (5)
      command_[i] = inner_loop_command(spec_.inner_loop, spec_.fluid, spec_.valve, point, tau_ref[i]);
      double flow_a, flow_b;
      valve_flows(spec_.valve, x[4 * n_ + i], p_a, p_b, ps, pt, flow_a, flow_b);
      const double leakage = s.leakage[i] * (p_a - p_b);
      const double rate_a = pressure_rate(beta, point.volume_a, flow_a, a_a * point.ydot, leakage);
      const double rate_b = pressure_rate(beta, point.volume_b, flow_b, -a_b * point.ydot, -leakage);
      rate_a_[i] = clamped_rate(p_a, rate_a, pt, ps);
      rate_b_[i] = clamped_rate(p_b, rate_b, pt, ps);
    }
  }

  // HydraulicPlant.rhs: x' of the state x under the held command.
  void rhs(const Vector& x, Vector& xdot) {
    terms(x, tau_ref_);
    q_ = x.head(n_);
    v_ = x.segment(n_, n_);
    arm_.accel(q_, v_, torque_, a_);
    xdot.head(n_) = v_;
    xdot.segment(n_, n_) = a_;
    xdot.segment(2 * n_, n_) = rate_a_;
    xdot.segment(3 * n_, n_) = rate_b_;
    xdot.segment(4 * n_, n_) = x.segment(5 * n_, n_);
    for (int i = 0; i < n_; ++i)
      xdot[5 * n_ + i] = spool_acceleration(spec_.valve, command_[i], x[4 * n_ + i], x[5 * n_ + i]);
  }

  const HydraulicSpec& spec_;
  Plant& arm_;
  int n_;
  Vector x_, tau_ref_, q_, v_, a_, y_, jacobian_, stop_, torque_, command_, rate_a_, rate_b_;
  Vector k1_, k2_, k3_, k4_, stage_;
};

}  // namespace nnsmc
