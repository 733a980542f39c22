// The run specification's structs of the hydraulic bench, with their field lists: declarations only, read
// by the binding layer and the loop. The implementation is nnsmc/plant/hydraulics/plant.hpp.
#pragma once

#include <vector>

#include "../model.hpp"
#include "chamber.hpp"
#include "cylinder_actuator.hpp"
#include "inner_loop.hpp"
#include "seal_friction.hpp"
#include "servo_valve.hpp"

namespace nnsmc {

// The actuators' constants over the joints, each one value per joint [SI] (ActuatorArrays of
// plant/hydraulics/actuator_arrays.py): areas (A_a, A_b), dead volumes, cross-port leakage,
// travel and end stops.
struct ActuatorArrays {
  Vector area_a, area_b, dead_volume, leakage, travel_low, travel_high;
  Vector stop_low, stop_high, stop_stiffness, stop_damping;
  std::vector<int> cylinders;  // joints driven by the cylinder; the others are rotary drives
};
NNSMC_FIELDS(ActuatorArrays, area_a, area_b, dead_volume, leakage, travel_low, travel_high, stop_low, stop_high,
             stop_stiffness, stop_damping, cylinders)

struct HydraulicSpec {
  FluidSpec fluid;
  ValveSpec valve;
  InnerLoopSpec inner_loop;
  CylinderSpec cylinder;
  ActuatorArrays arrays;
  SealFrictionArrays seal_friction;
  Vector initial_state;  // the state HydraulicPlant.start gives, computed in Python (6 n)
};
NNSMC_FIELDS(HydraulicSpec, fluid, valve, inner_loop, cylinder, arrays, seal_friction, initial_state)

// The run's log of the hydraulic signals (HydraulicPlant.signals), one row per logged sample.
struct HydraulicLog {
  RowMatrix p_a, p_b, spool, valve_command, stop_torque, valve_saturated;

  void resize(long rows, int n) {
    for (RowMatrix* m : {&p_a, &p_b, &spool, &valve_command, &stop_torque, &valve_saturated}) m->resize(rows, n);
  }
};
NNSMC_FIELDS(HydraulicLog, p_a, p_b, spool, valve_command, stop_torque, valve_saturated)

}  // namespace nnsmc
