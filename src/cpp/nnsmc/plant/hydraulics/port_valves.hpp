// The chambers' relief valves to tank and check valves from tank. Twin of
// plant/hydraulics/port_valves.py.
#pragma once

#include <algorithm>

#include "nnsmc/plant/hydraulics/port_valves_spec.hpp"

namespace nnsmc {

// relief_flow: out of a chamber at gauge pressure p [m^3/s].
inline double relief_flow(const PortValveSpec& s, double p) { return s.relief_slope * std::max(p - s.relief_pressure, 0.0); }

// check_flow: into a chamber at gauge pressure p from the tank line [m^3/s].
inline double check_flow(const PortValveSpec& s, double p, double tank_pressure) {
  return s.check_slope * std::max(tank_pressure - s.check_cracking - p, 0.0);
}

}  // namespace nnsmc
