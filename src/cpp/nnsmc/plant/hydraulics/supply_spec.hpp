// The run specification's struct of the hydraulic supply, with its field list: declarations only.
// The implementation is nnsmc/plant/hydraulics/supply.hpp.
#pragma once

#include "nnsmc/fields.hpp"

namespace nnsmc {

// SupplySpec (plant/hydraulics/supply.py): the pump model or an ideal supply, the pump's flow
// [m^3/s], the relief's cracking [Pa] and slope [m^3/(s Pa)], the line volume [m^3], and the
// accumulator's gas volume [m^3], pre-charge [Pa] absolute and polytropic exponent [-].
struct SupplySpec {
  bool pump = false;
  double pump_flow = 0.0, relief_pressure = 0.0, relief_slope = 0.0, line_volume = 0.0;
  double accumulator_volume = 0.0, accumulator_precharge = 0.0, accumulator_exponent = 1.4;
};
NNSMC_FIELDS(SupplySpec, pump, pump_flow, relief_pressure, relief_slope, line_volume, accumulator_volume,
             accumulator_precharge, accumulator_exponent)

}  // namespace nnsmc
