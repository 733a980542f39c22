// The run specification's structs of the chambers' fluid, with their field lists: declarations only, read
// by the binding layer and the loop. The implementation is nnsmc/plant/hydraulics/chamber.hpp.
#pragma once

#include "nnsmc/fields.hpp"

namespace nnsmc {

// FluidSpec (plant/hydraulics/chamber.py): supply and return [Pa] gauge, the liquid's bulk modulus
// [Pa], the free-air fraction at atmospheric pressure [-] and the vapour pressure [Pa] gauge.
struct FluidSpec {
  double supply_pressure = 0.0, tank_pressure = 0.0, bulk_modulus = 0.0, air_fraction = 0.0,
         vapour_pressure = 0.0;
};
NNSMC_FIELDS(FluidSpec, supply_pressure, tank_pressure, bulk_modulus, air_fraction, vapour_pressure)

}  // namespace nnsmc
