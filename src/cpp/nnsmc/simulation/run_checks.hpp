// The checks of a run specification, made for every run of a batch before any starts (simulate_batch in
// simulation.cpp): the sizes and ranges of its parts, and its closed sets agreeing with each other. Each
// refusal is a std::invalid_argument that names the part.
#pragma once

#include <stdexcept>
#include <string>
#include <variant>

#include "nnsmc/simulation/simulator_spec.hpp"

namespace nnsmc {

inline void check_spec(const RunSpec& spec) {
  const Eigen::Index n = spec.q0.size();
  if (!spec.controller.nominal || !spec.plant.robot)
    throw std::invalid_argument("run specification without a nominal model or a plant model");
  if (spec.controller.nominal->nv() != n || spec.v0.size() != n || reference_dof(spec.reference) != n)
    throw std::invalid_argument("run specification: sizes of q0, v0, the reference and the model differ");
  check_reference(spec.reference, n);
  const PlantSpec& plant = spec.plant;
  if (plant.robot->nv() != n) throw std::invalid_argument("plant model of another size");
  if (plant.attachment.joint < 0 || plant.attachment.joint >= plant.robot->model.njoints)
    throw std::invalid_argument("payload joint out of range");
  const PayloadChanges& changes = plant.changes;
  if (changes.steps.empty() || changes.steps.size() != changes.masses.size() || changes.steps[0] != 0)
    throw std::invalid_argument("payload changes: one mass per change, the first at period 0");
  if (plant.friction.viscous.size() != n || plant.friction.coulomb.size() != n)
    throw std::invalid_argument("joint friction: one viscous and one Coulomb coefficient per joint");
  if (plant.actuators.torque.size() != n || (plant.actuators.rate.size() && plant.actuators.rate.size() != n))
    throw std::invalid_argument("actuator limits: one per joint");
  if (spec.steps < 1 || spec.every < 1 || !(spec.dt > 0.0))
    throw std::invalid_argument("run specification: steps, every and dt must be positive");
  const bool generated = spec.dynamics == RigidBodyTerms::GENERATED;
  if ((spec.controller.nominal->generated != nullptr) != generated || (plant.robot->generated != nullptr) != generated)
    throw std::invalid_argument(std::string("run specification: dynamics is ") +
                                (generated ? "generated" : "pinocchio") +
                                ", but a model evaluates by the other dynamics");
  if (const SampledTorqueDrive* torque = std::get_if<SampledTorqueDrive>(&spec.drive))
    if (torque->substeps < 1) throw std::invalid_argument("run specification: substeps must be positive");
  if (const HydraulicDrive* drive = std::get_if<HydraulicDrive>(&spec.drive)) {
    const HydraulicSpec& h = drive->bench;
    const ActuatorArrays& arrays = h.arrays;
    if (drive->substeps < 1) throw std::invalid_argument("run specification: substeps must be positive");
    if (h.initial_state.size() != 6 * n + 1)
      throw std::invalid_argument("hydraulic initial state: 6 nv + 1 numbers");
    if (h.stepping.atol.size() != 6 * n + 1 || h.stepping.substeps < 0 || h.stepping.max_steps < 1)
      throw std::invalid_argument("hydraulic steps: 6 nv + 1 absolute tolerances, substeps >= 0, max_steps >= 1");
    for (const Vector* x : {&arrays.area_a, &arrays.area_b, &arrays.dead_volume, &arrays.leakage, &arrays.travel_low,
                            &arrays.travel_high, &arrays.stop_low, &arrays.stop_high, &arrays.stop_stiffness,
                            &arrays.stop_damping})
      if (x->size() != n) throw std::invalid_argument("hydraulic actuators: one value per joint");
    const SealFrictionArrays& seals = h.seal_friction;
    for (const Vector* x : {&seals.coulomb, &seals.breakaway, &seals.pressure_coefficient, &seals.viscous,
                            &seals.stribeck_velocity, &seals.smoothing_velocity})
      if (x->size() != n) throw std::invalid_argument("hydraulic seal friction: one value per joint");
    for (int joint : arrays.cylinders)
      if (joint < 0 || joint >= n) throw std::invalid_argument("hydraulic cylinder joint out of range");
  }
  if (spec.measurement)
    for (const RowMatrix* noise : {&spec.measurement->position_noise, &spec.measurement->velocity_noise})
      if (noise->size() && (noise->rows() < spec.steps || noise->cols() != n))
        throw std::invalid_argument("measurement noise table: one row of nv samples per control period");
  check_controller(spec.controller, n);
}

}  // namespace nnsmc
