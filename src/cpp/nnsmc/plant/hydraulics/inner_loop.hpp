// From a joint-torque command to a valve command: the torque loop with load-velocity compensation,
// the direct mode (static flow inverse) and the valve mode (amplifier gain, no pressure feedback). Twin of plant/hydraulics/inner_loop.py, where the
// derivation is.
#pragma once

#include <algorithm>
#include <cmath>

#include "nnsmc/plant/hydraulics/inner_loop_spec.hpp"
#include "nnsmc/plant/hydraulics/chamber.hpp"
#include "nnsmc/plant/hydraulics/servo_valve.hpp"

namespace nnsmc {

// One actuator's constants and its state at an evaluation of the right-hand side.
struct ActuatorPoint {
  double area_a, area_b, leakage;  // [m^2 or m^3/rad], [m^3/(s Pa)]
  double jacobian, ydot, p_a, p_b, volume_a, volume_b;
};

// actuator_force: F = tau / J, with |J| kept above 1e-4 and its sign.
inline double actuator_force(double tau, double jacobian) {
  const double safe = (jacobian >= 0.0 ? 1.0 : -1.0) * std::max(std::abs(jacobian), 1e-4);
  return tau / safe;
}

// InnerLoop._direct_pressures: the chamber pressures that give F* about the mid pressure, within tank and supply.
inline void direct_pressures(const FluidSpec& fluid, const ActuatorPoint& a, double force_ref, double& p_a,
                             double& p_b) {
  const double ps = fluid.supply_pressure, pt = fluid.tank_pressure;
  const double mid = 0.5 * (ps + pt);
  const double shift = (force_ref - mid * (a.area_a - a.area_b)) / (a.area_a + a.area_b);
  p_a = std::min(std::max(mid + shift, pt), ps);
  p_b = std::min(std::max(mid - shift, pt), ps);
}

// InnerLoop._direct_flow: the direct mode's steady flow into chamber a at those pressures.
inline double direct_flow(const ActuatorPoint& a, double p_a, double p_b) {
  return a.area_a * a.ydot + a.leakage * (p_a - p_b);
}

// InnerLoop._direct: the opening that passes the steady flow at the pressures that give F*.
inline double direct_command(const FluidSpec& fluid, const ValveSpec& valve, const ActuatorPoint& a,
                             double force_ref) {
  double p_a, p_b;
  direct_pressures(fluid, a, force_ref, p_a, p_b);
  const double flow = direct_flow(a, p_a, p_b);
  return valve_opening_for(valve, flow, p_a, p_b, fluid.supply_pressure, fluid.tank_pressure, a.area_b / a.area_a);
}

// InnerLoop._valve: u = F* / F_stall in the command's direction, plus the optional flow feed-forward at
// mid pressure. Reads no pressure.
inline double valve_command(const InnerLoopSpec& loop, const FluidSpec& fluid, const ValveSpec& valve,
                            const ActuatorPoint& a, double force_ref) {
  const double ps = fluid.supply_pressure, pt = fluid.tank_pressure;
  const double stall = force_ref >= 0.0 ? a.area_a * ps - a.area_b * pt : a.area_b * ps - a.area_a * pt;
  const double command = force_ref / stall;
  if (!loop.flow_feedforward) return command;
  const double mid = 0.5 * (ps + pt);
  return command + valve_opening_for(valve, a.area_a * a.ydot, mid, mid, ps, pt, a.area_b / a.area_a);
}

// InnerLoop.force_error: F* - F_h at the point's pressures.
inline double force_error(const ActuatorPoint& a, double tau_ref) {
  return actuator_force(tau_ref, a.jacobian) - (a.area_a * a.p_a - a.area_b * a.p_b);
}

// InnerLoop._flow_demand: the torque loop's wanted sum_k A_k c_k' / V_k [1/s].
inline double flow_demand(const InnerLoopSpec& loop, const FluidSpec& fluid, const ActuatorPoint& a,
                          double force_ref, double integral = 0.0) {
  const double a_a = a.area_a, a_b = a.area_b, beta = fluid.bulk_modulus;
  const double force = a_a * a.p_a - a_b * a.p_b;
  double wanted = loop.force_bandwidth * (force_ref - force + integral) / beta;
  wanted = wanted + a.ydot * (a_a * a_a / a.volume_a + a_b * a_b / a.volume_b);
  const double leakage = a.leakage * (a.p_a - a.p_b);
  return wanted + leakage * (a_a / a.volume_a + a_b / a.volume_b);
}

// InnerLoop._gain_drops: the pressure drops across the edges the torque loop's gain assumes open.
inline void gain_drops(const FluidSpec& fluid, const ActuatorPoint& a, double wanted, double& drop_a,
                       double& drop_b) {
  const double ps = fluid.supply_pressure, pt = fluid.tank_pressure;
  const bool forward = wanted >= 0.0;
  drop_a = forward ? ps - a.p_a : a.p_a - pt;
  drop_b = forward ? a.p_b - pt : ps - a.p_b;
}

// InnerLoop.command: the valve command u (fraction of full opening, unsaturated); `integral` is the
// sampled loop's integral term [N or N m].
inline double inner_loop_command(const InnerLoopSpec& loop, const FluidSpec& fluid, const ValveSpec& valve,
                                 const ActuatorPoint& a, double tau_ref, double integral = 0.0) {
  const double force_ref = actuator_force(tau_ref, a.jacobian);
  if (loop.mode == InnerLoopMode::DIRECT) return direct_command(fluid, valve, a, force_ref);
  if (loop.mode == InnerLoopMode::VALVE) return valve_command(loop, fluid, valve, a, force_ref);
  const double wanted = flow_demand(loop, fluid, a, force_ref, integral);
  double drop_a, drop_b;
  gain_drops(fluid, a, wanted, drop_a, drop_b);
  const double a_a = a.area_a, a_b = a.area_b, tr = valve.transition_pressure;
  const double g_a = std::abs(signed_sqrt(drop_a, tr)), g_b = std::abs(signed_sqrt(drop_b, tr));
  const double gain = valve.flow_coefficient * (a_a * g_a / a.volume_a + a_b * g_b / a.volume_b);
  return wanted / std::max(gain, 1e-12);
}

// InnerLoop.branches: the values at whose zeros inner_loop_command is continuous but not smooth, into out.
inline void inner_loop_branches(const InnerLoopSpec& loop, const FluidSpec& fluid, const ActuatorPoint& a,
                                double tau_ref, double out[3]) {
  const double force_ref = actuator_force(tau_ref, a.jacobian);
  out[1] = out[2] = 1.0;
  if (loop.mode == InnerLoopMode::DIRECT) {
    double p_a, p_b;
    direct_pressures(fluid, a, force_ref, p_a, p_b);
    out[0] = direct_flow(a, p_a, p_b);
  } else if (loop.mode == InnerLoopMode::VALVE) {
    out[0] = loop.flow_feedforward ? force_ref * a.ydot : force_ref;
  } else {
    out[0] = flow_demand(loop, fluid, a, force_ref);
    gain_drops(fluid, a, out[0], out[1], out[2]);
  }
}

}  // namespace nnsmc
