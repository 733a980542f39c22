// The servo valve: second-order spool and turbulent orifice flows. Twin of
// plant/hydraulics/servo_valve.py (the equations and their assumptions are documented there).
#pragma once

#include <algorithm>
#include <cmath>

#include "../../hydraulics/servo_valve.hpp"
#include "../../model.hpp"

namespace nnsmc {

// signed_sqrt: sqrt(|dp|) sign(dp) with a laminar region below `transition` [sqrt(Pa)].
inline double signed_sqrt(double dp, double transition) {
  return dp / std::sqrt(std::sqrt(dp * dp + transition * transition));
}

// ServoValve.spool_acceleration: x_v'' [1/s^2] for command u.
inline double spool_acceleration(const ValveSpec& valve, double u, double x, double xdot) {
  const double w = valve.omega;
  const double target = std::min(std::max(u, -1.0), 1.0);
  return w * w * (target - x) - 2.0 * valve.damping * w * xdot;
}

// ServoValve.opening: the effective orifice opening x_e in [-1, 1].
inline double valve_opening(const ValveSpec& valve, double x) {
  x = std::min(std::max(x, -1.0), 1.0);
  const double o = valve.overlap;
  if (o == 0.0) return x;
  return sign(x) * std::max(std::abs(x) - o, 0.0) / (1.0 - o);
}

// ServoValve.flows: the flows into chambers a and b [m^3/s] at spool position x.
inline void valve_flows(const ValveSpec& valve, double x, double p_a, double p_b, double p_s, double p_t,
                        double& q_a, double& q_b) {
  const double x_e = valve_opening(valve, x);
  const double k = valve.flow_coefficient, tr = valve.transition_pressure;
  const bool forward = x_e >= 0.0;
  const double g_a = signed_sqrt(forward ? p_s - p_a : p_a - p_t, tr);
  const double g_b = signed_sqrt(forward ? p_b - p_t : p_s - p_b, tr);
  q_a = k * x_e * g_a;
  q_b = -k * x_e * g_b;
}

// ServoValve.opening_for: the static inverse of the flows, the opening that passes q_a into a.
inline double valve_opening_for(const ValveSpec& valve, double q_a, double p_a, double p_b, double p_s,
                                double p_t, double area_ratio) {
  const double k = valve.flow_coefficient, tr = valve.transition_pressure;
  const bool forward = q_a >= 0.0;
  const double g_a = std::abs(signed_sqrt(forward ? p_s - p_a : p_a - p_t, tr));
  const double g_b = std::abs(signed_sqrt(forward ? p_b - p_t : p_s - p_b, tr));
  const double g = std::min(g_a, g_b / std::max(area_ratio, 1e-12));
  return q_a / (k * std::max(g, std::sqrt(tr) * 1e-3));
}

}  // namespace nnsmc
