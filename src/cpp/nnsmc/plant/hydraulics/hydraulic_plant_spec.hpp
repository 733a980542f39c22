// The run specification's structs of the hydraulic bench, with their field lists: declarations only, read
// by the binding layer and the loop. The implementation is nnsmc/plant/hydraulics/hydraulic_plant.hpp.
#pragma once

#include <cmath>
#include <vector>

#include "nnsmc/model/robot_model.hpp"
#include "nnsmc/plant/integrators_spec.hpp"
#include "nnsmc/plant/hydraulics/chamber_spec.hpp"
#include "nnsmc/plant/hydraulics/cylinder_actuator_spec.hpp"
#include "nnsmc/plant/hydraulics/inner_loop_spec.hpp"
#include "nnsmc/plant/hydraulics/port_valves_spec.hpp"
#include "nnsmc/plant/hydraulics/seal_friction_spec.hpp"
#include "nnsmc/plant/hydraulics/servo_valve_spec.hpp"
#include "nnsmc/plant/hydraulics/supply_spec.hpp"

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

// StepSpec (plant/hydraulics/stepping.py): fixed RK4 substeps per period (0: error-controlled
// Dormand-Prince steps), their relative tolerance, the absolute tolerance per state entry, the
// most steps one period may take, the factors of the step-size rule (the arm's StepControl), and
// twice the step across a kink as a fraction of the step that found it (kink_location.KINK_WINDOW;
// 1: kinks not located).
struct StepSpec {
  int substeps = 0;
  double rtol = 0.0;
  Vector atol;
  int max_steps = 0;
  StepControlSpec control;
  double kink_window = 1.0;
};
NNSMC_FIELDS(StepSpec, substeps, rtol, atol, max_steps, control, kink_window)

struct HydraulicSpec {
  FluidSpec fluid;
  ValveSpec valve;
  InnerLoopSpec inner_loop;
  CylinderSpec cylinder;
  ActuatorArrays arrays;
  SealFrictionArrays seal_friction;
  PortValveSpec ports;
  SupplySpec supply;
  StepSpec stepping;
  Vector initial_state;  // the state HydraulicPlant.start gives, computed in Python (6 n + 1)
};
NNSMC_FIELDS(HydraulicSpec, fluid, valve, inner_loop, cylinder, arrays, seal_friction, ports, supply, stepping,
             initial_state)

// HydraulicState (plant/hydraulics/bench_spec.py): the bench's state at the end of a run, which
// HydraulicPlant.restore_state takes by name: the state (6 n + 1) and the ledger (13 n + 4), the
// torque command held, the valves' play memory, the sampled loop's command, integral and sample
// count, and the error-controlled step carried to the next period [s].
struct HydraulicState {
  Vector state, ledger, command, memory, loop_command, loop_integral;
  long sample = 0;
  double step = INFINITY;
};
NNSMC_FIELDS(HydraulicState, state, ledger, command, memory, loop_command, loop_integral, sample, step)

// The run's log of the hydraulic signals (HydraulicPlant.signals), one row per logged sample: n
// columns each, the ledger's (balances.py) in its order, and the supply's five.
struct HydraulicLog {
  RowMatrix p_a, p_b, spool, valve_command, stop_torque, valve_saturated, content_a, content_b;
  RowMatrix oil_valve_a, oil_valve_b, oil_leakage, oil_relief_a, oil_relief_b, oil_check_a, oil_check_b,
      oil_supply_draw;
  RowMatrix energy_valve_loss, energy_leakage_loss, energy_relief_loss, energy_check_loss, energy_work;
  RowMatrix supply;

  // The per-joint blocks of the ledger, in the ledger's order.
  RowMatrix* ledger(int block) {
    RowMatrix* blocks[] = {&oil_valve_a,       &oil_valve_b,         &oil_leakage,        &oil_relief_a,
                           &oil_relief_b,      &oil_check_a,         &oil_check_b,        &oil_supply_draw,
                           &energy_valve_loss, &energy_leakage_loss, &energy_relief_loss, &energy_check_loss,
                           &energy_work};
    return blocks[block];
  }
  static constexpr int kLedgerBlocks = 13;

  void resize(long rows, int n) {
    for (RowMatrix* m : {&p_a, &p_b, &spool, &valve_command, &stop_torque, &valve_saturated, &content_a, &content_b})
      m->resize(rows, n);
    for (int b = 0; b < kLedgerBlocks; ++b) ledger(b)->resize(rows, n);
    supply.resize(rows, 5);
  }
};
NNSMC_FIELDS(HydraulicLog, p_a, p_b, spool, valve_command, stop_torque, valve_saturated, content_a, content_b,
             oil_valve_a, oil_valve_b, oil_leakage, oil_relief_a, oil_relief_b, oil_check_a, oil_check_b,
             oil_supply_draw, energy_valve_loss, energy_leakage_loss, energy_relief_loss, energy_check_loss,
             energy_work, supply)

}  // namespace nnsmc
