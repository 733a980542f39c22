// The supply node: pump, relief valve, line and accumulator. Twin of plant/hydraulics/supply.py.
#pragma once

#include <algorithm>
#include <cmath>

#include "nnsmc/plant/hydraulics/supply_spec.hpp"
#include "nnsmc/plant/hydraulics/chamber.hpp"

namespace nnsmc {

// supply.gas_volume: V_g [m^3] at gauge supply pressure p [Pa].
inline double gas_volume(const SupplySpec& s, double p) {
  const double absolute = p + kAtmosphericPressure;
  if (s.accumulator_volume == 0.0 || absolute <= s.accumulator_precharge) return s.accumulator_volume;
  return s.accumulator_volume * std::pow(s.accumulator_precharge / absolute, 1.0 / s.accumulator_exponent);
}

// supply.capacitance: dc_s/dp_s [m^3/Pa].
inline double supply_capacitance(const SupplySpec& s, const FluidSpec& f, double p) {
  const double sigma = specific_volume(f, p);
  const double gas = gas_volume(s, p);
  const double absolute = p + kAtmosphericPressure;
  double filling = 0.0;
  if (s.accumulator_volume > 0.0 && absolute > s.accumulator_precharge)
    filling = gas / (s.accumulator_exponent * absolute);
  const double stored = s.line_volume + s.accumulator_volume - gas;
  return filling / sigma + stored * oil_compressibility(f, p) / (sigma * sigma);
}

// supply.relief_flow: Q_r [m^3/s] at gauge p [Pa].
inline double supply_relief_flow(const SupplySpec& s, double p) { return s.relief_slope * std::max(p - s.relief_pressure, 0.0); }

}  // namespace nnsmc
