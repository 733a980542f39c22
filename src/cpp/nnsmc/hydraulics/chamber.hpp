// The run specification's structs of the chambers' fluid, with their field lists: declarations only, read
// by the binding layer and the loop. The implementation is nnsmc/plant/hydraulics/chamber.hpp.
#pragma once

namespace nnsmc {

// FluidParameters: supply and return [Pa] gauge, and the constant effective bulk modulus [Pa].
struct FluidSpec {
  double supply_pressure = 0.0, tank_pressure = 0.0, bulk_modulus = 0.0;
};
NNSMC_FIELDS(FluidSpec, supply_pressure, tank_pressure, bulk_modulus)

}  // namespace nnsmc
