// The run specification's structs of the encoder model, with their field lists: declarations only, read by
// the binding layer and the loop. The implementation is nnsmc/plant/measurement.hpp.
#pragma once

#include "nnsmc/model/robot_model.hpp"

namespace nnsmc {

struct MeasurementSpec {
  double resolution = 0.0;  // encoder count [rad]; 0 for no quantization
  double beta = 1.0;        // filter factor 1 - exp(-2 pi f_c Ts); 1 for no filter
  RowMatrix position_noise, velocity_noise;  // (steps, n) [rad], [rad/s], or empty
};
NNSMC_FIELDS(MeasurementSpec, resolution, beta, position_noise, velocity_noise)

}  // namespace nnsmc
