// The actuator chambers: pressure build-up with a constant bulk modulus, and the clamps at tank and
// supply pressure. Twin of plant/hydraulics/chamber.py.
#pragma once

namespace nnsmc {

// FluidParameters: supply and return [Pa] gauge, and the constant effective bulk modulus [Pa].
struct FluidSpec {
  double supply_pressure = 0.0, tank_pressure = 0.0, bulk_modulus = 0.0;
};
NNSMC_FIELDS(FluidSpec, supply_pressure, tank_pressure, bulk_modulus)

}  // namespace nnsmc
