// The run specification's struct of the chambers' relief and check valves, with its field list:
// declarations only. The implementation is nnsmc/plant/hydraulics/port_valves.hpp.
#pragma once

#include "nnsmc/fields.hpp"

namespace nnsmc {

// PortValveSpec (plant/hydraulics/port_valves.py): relief cracking [Pa] and slope [m^3/(s Pa)],
// check-valve cracking below tank [Pa] and slope [m^3/(s Pa)].
struct PortValveSpec {
  double relief_pressure = 0.0, relief_slope = 0.0, check_cracking = 0.0, check_slope = 0.0;
};
NNSMC_FIELDS(PortValveSpec, relief_pressure, relief_slope, check_cracking, check_slope)

}  // namespace nnsmc
