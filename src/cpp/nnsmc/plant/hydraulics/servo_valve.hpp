// The servo valve: second-order spool (slew-limited), hysteresis, turbulent orifice flows (underlapped).
// Twin of
// plant/hydraulics/servo_valve.py (the equations and their assumptions are documented there).
#pragma once

#include <algorithm>
#include <cmath>

#include "nnsmc/plant/hydraulics/servo_valve_spec.hpp"
#include "nnsmc/model/robot_model.hpp"

namespace nnsmc {

// signed_sqrt: sqrt(|dp|) sign(dp) with a laminar region below `transition` [sqrt(Pa)].
inline double signed_sqrt(double dp, double transition) {
  return dp / std::sqrt(std::sqrt(dp * dp + transition * transition));
}

// ServoValve.spool_acceleration: x_v'' [1/s^2] for command u, the slew limit applied.
inline double spool_acceleration(const ValveSpec& valve, double u, double x, double xdot) {
  const double w = valve.omega, zeta = valve.damping, limit = valve.slew_limit;
  const double target = std::min(std::max(u, -1.0), 1.0);
  if (limit == 0.0) return w * w * (target - x) - 2.0 * zeta * w * xdot;
  const double demand = std::min(std::max(w / (2.0 * zeta) * (target - x), -limit), limit);
  return 2.0 * zeta * w * (demand - xdot);
}

// ServoValve.played: the play operator's output for command u and the last sample's output memory.
inline double valve_played(const ValveSpec& valve, double u, double memory) {
  const double half = 0.5 * valve.hysteresis;
  if (half == 0.0) return u;
  return std::min(std::max(memory, u - half), u + half);
}

// ServoValve.opening: the effective orifice opening x_e in [-1, 1].
inline double valve_opening(const ValveSpec& valve, double x) {
  x = std::min(std::max(x, -1.0), 1.0);
  const double o = valve.overlap;
  if (o == 0.0) return x;
  return sign(x) * std::max(std::abs(x) - o, 0.0) / (1.0 - o);
}

// ServoValve.edges: the four metering edges' flows [m^3/s], supply to a, a to tank, supply to b, b to tank.
inline void valve_edges(const ValveSpec& valve, double x, double p_a, double p_b, double p_s, double p_t,
                        double edges[4]) {
  const double k = valve.flow_coefficient, tr = valve.transition_pressure, underlap = valve.underlap;
  if (underlap > 0.0) {  // all four edges, the null leakage's
    x = std::min(std::max(x, -1.0), 1.0);
    const double e_plus = std::max(x + underlap, 0.0) / (1.0 + underlap);
    const double e_minus = std::max(underlap - x, 0.0) / (1.0 + underlap);
    edges[0] = k * e_plus * signed_sqrt(p_s - p_a, tr);
    edges[1] = k * e_minus * signed_sqrt(p_a - p_t, tr);
    edges[2] = k * e_minus * signed_sqrt(p_s - p_b, tr);
    edges[3] = k * e_plus * signed_sqrt(p_b - p_t, tr);
    return;
  }
  const double x_e = valve_opening(valve, x);
  const bool forward = x_e >= 0.0;
  edges[0] = forward ? k * x_e * signed_sqrt(p_s - p_a, tr) : 0.0;
  edges[1] = forward ? 0.0 : k * (-x_e) * signed_sqrt(p_a - p_t, tr);
  edges[2] = forward ? 0.0 : k * (-x_e) * signed_sqrt(p_s - p_b, tr);
  edges[3] = forward ? k * x_e * signed_sqrt(p_b - p_t, tr) : 0.0;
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
