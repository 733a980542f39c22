// The bench's switching functions: the zeros of each are kinks (or jumps) of its right-hand side.
// Twin of plant/hydraulics/kinks.py, where the list and its reasons are; HydraulicPlant::switches
// (hydraulic_stepping.cpp) fills them per actuator and for the supply.
#pragma once

#include "nnsmc/plant/hydraulics/hydraulic_plant_spec.hpp"
#include "nnsmc/plant/hydraulics/inner_loop.hpp"

namespace nnsmc {

constexpr int kJointSwitches = 22;   // kinks.JOINT_SWITCHES
constexpr int kSupplySwitches = 2;   // kinks.SUPPLY_SWITCHES

// kinks.switching_values of actuator i at its point of the state x (n joints): g[f n + i] for the 22
// functions f, from the spool's target (the command through the play), the actuator's position y, the
// joint's Coulomb friction coefficient and the inner loop's three branch values (inner_loop_branches; 1
// where the command is held).
inline void actuator_switches(const HydraulicSpec& spec, const ActuatorPoint& point, const Vector& x, int i, int n,
                              double target, double y, double coulomb, const double branches[3], Vector& g) {
  const ActuatorArrays& s = spec.arrays;
  const double v = x[n + i], c_a = x[2 * n + i], c_b = x[3 * n + i], x_v = x[4 * n + i];
  const double edge = spec.valve.overlap > 0.0 ? spec.valve.overlap : spec.valve.underlap;
  const double relief = spec.ports.relief_pressure, check = spec.fluid.tank_pressure - spec.ports.check_cracking;
  const double vapour = specific_volume(spec.fluid, spec.fluid.vapour_pressure);
  const double low = s.stop_low[i], high = s.stop_high[i], k = s.stop_stiffness[i], d = s.stop_damping[i];
  const double dead = s.dead_volume[i], half_dead = 0.5 * dead, ydot = point.ydot;
  const double values[kJointSwitches] = {target - 1.0,
                                         target + 1.0,
                                         x_v - 1.0,
                                         x_v + 1.0,
                                         x_v - edge,
                                         x_v + edge,
                                         point.p_a - relief,
                                         point.p_b - relief,
                                         check - point.p_a,
                                         check - point.p_b,
                                         point.volume_a / c_a - vapour,
                                         point.volume_b / c_b - vapour,
                                         y - low,
                                         y - high,
                                         k * (low - y) - d * ydot,
                                         k * (high - y) - d * ydot,
                                         dead + s.area_a[i] * (y - s.travel_low[i]) - half_dead,
                                         dead + s.area_b[i] * (s.travel_high[i] - y) - half_dead,
                                         coulomb > 0.0 ? v : 1.0,
                                         branches[0],
                                         branches[1],
                                         branches[2]};
  for (int f = 0; f < kJointSwitches; ++f) g[f * n + i] = values[f];
}

// kinks.switching_values of the supply at gauge p_s [Pa]: its relief and the accumulator's pre-charge.
inline void supply_switches(const SupplySpec& supply, double p_s, int n, Vector& g) {
  g[kJointSwitches * n] = p_s - supply.relief_pressure;
  g[kJointSwitches * n + 1] = p_s + kAtmosphericPressure - supply.accumulator_precharge;
}

}  // namespace nnsmc
