// The run specification's structs of the servo valve, with their field lists: declarations only, read by
// the binding layer and the loop. The implementation is nnsmc/plant/hydraulics/servo_valve.hpp.
#pragma once

#include "nnsmc/model/robot_model.hpp"

namespace nnsmc {

struct ValveSpec {
  double omega = 0.0;                // spool natural frequency [rad/s]
  double damping = 0.0;              // spool damping ratio [-]
  double overlap = 0.0;              // dead band, fraction of the full opening [-]
  double transition_pressure = 0.0;  // laminar-turbulent transition [Pa]
  double flow_coefficient = 0.0;     // k_v = Q_n / sqrt(dp_n) [m^3/(s sqrt(Pa))]
  double underlap = 0.0;             // each edge's opening at centre, null leakage [-]
  double slew_limit = 0.0;           // largest spool velocity [1/s], 0: none
  double hysteresis = 0.0;           // play width of the command [-]
};
NNSMC_FIELDS(ValveSpec, omega, damping, overlap, transition_pressure, flow_coefficient, underlap, slew_limit,
             hysteresis)

}  // namespace nnsmc
