// The run specification's struct of the actuators' seal friction, with its field list: declarations only,
// read by the binding layer and the loop. The implementation is nnsmc/plant/hydraulics/seal_friction.hpp.
#pragma once

#include "nnsmc/fields.hpp"
#include "nnsmc/model/robot_model.hpp"

namespace nnsmc {

// SealFrictionArrays of plant/hydraulics/seal_friction.py, one value per joint: F_c, F_s [N or N m],
// k_p [N/Pa or N m/Pa], b [N s/m or N m s/rad], v_s and v_eps [m/s or rad/s].
struct SealFrictionArrays {
  Vector coulomb, breakaway, pressure_coefficient, viscous, stribeck_velocity, smoothing_velocity;
};
NNSMC_FIELDS(SealFrictionArrays, coulomb, breakaway, pressure_coefficient, viscous, stribeck_velocity,
             smoothing_velocity)

}  // namespace nnsmc
