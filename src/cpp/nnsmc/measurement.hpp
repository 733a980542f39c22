// What the controller sees: encoder quantization, backward-difference velocity, optional first-order
// filter, additive noise. Twin of plant/measurement.py; the noise samples are drawn on the
// Python side from the model's seeded generator, in the Sensor's order, and passed in.
#pragma once

#include "model.hpp"

namespace nnsmc {

struct MeasurementSpec {
  double resolution = 0.0;  // encoder count [rad]; 0 for no quantization
  double beta = 1.0;        // filter factor 1 - exp(-2 pi f_c Ts); 1 for no filter
  RowMatrix position_noise, velocity_noise;  // (steps, n) [rad], [rad/s], or empty
};
NNSMC_FIELDS(MeasurementSpec, resolution, beta, position_noise, velocity_noise)

}  // namespace nnsmc
