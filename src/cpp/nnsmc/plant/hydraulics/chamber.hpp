// The chambers' oil: the entrained-air equation of state, its vapour pressure and the energy it
// stores. Twin of plant/hydraulics/chamber.py (Oil), where the equations and their sources are.
#pragma once

#include <algorithm>
#include <cmath>

#include "nnsmc/plant/hydraulics/chamber_spec.hpp"

namespace nnsmc {

constexpr double kAtmosphericPressure = 101325.0;  // [Pa] absolute, parameters.ATMOSPHERIC_PRESSURE

// Oil.specific_volume: sigma(p) [-], the volume of a unit content at gauge pressure p [Pa].
inline double specific_volume(const FluidSpec& f, double p) {
  const double alpha = f.air_fraction;
  return (1.0 - alpha) * (1.0 - p / f.bulk_modulus) + alpha * kAtmosphericPressure / (p + kAtmosphericPressure);
}

// Oil.pressure: the gauge pressure [Pa] at r = V / c (or the vapour pressure).
inline double oil_pressure(const FluidSpec& f, double ratio) {
  const double alpha = f.air_fraction, beta = f.bulk_modulus, atm = kAtmosphericPressure;
  const double a = (1.0 - alpha) * (1.0 + atm / beta);
  const double b = (1.0 - alpha) / beta;
  const double c = alpha * atm;
  const double d = a - ratio;
  const double root = std::sqrt(d * d + 4.0 * b * c);
  const double absolute = d >= 0.0 ? (d + root) / (2.0 * b) : 2.0 * c / std::max(root - d, 1e-300);
  return std::max(absolute - atm, f.vapour_pressure);
}

// Oil.energy: e(p) [J/m^3], the energy a unit content stores at gauge p (liquid branch).
inline double oil_energy(const FluidSpec& f, double p) {
  const double alpha = f.air_fraction, atm = kAtmosphericPressure;
  const double absolute = p + atm;
  const double air = alpha * atm * (std::log(absolute / atm) + atm / absolute - 1.0);
  return (1.0 - alpha) * p * p / (2.0 * f.bulk_modulus) + air;
}

// Oil.enthalpy: h(p) = e + p sigma [J/m^3].
inline double oil_enthalpy(const FluidSpec& f, double p) { return oil_energy(f, p) + p * specific_volume(f, p); }

// Oil.compressibility: -dsigma/dp [1/Pa].
inline double oil_compressibility(const FluidSpec& f, double p) {
  const double alpha = f.air_fraction, atm = kAtmosphericPressure;
  const double absolute = p + atm;
  return (1.0 - alpha) / f.bulk_modulus + alpha * atm / (absolute * absolute);
}

}  // namespace nnsmc
