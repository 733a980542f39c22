// The true plant, eq. (1): the robot carrying the current payload, joint friction, forward dynamics
// by aba. Twin of plant/plant.py; the definitions are in plants.cpp.
#pragma once

#include "nnsmc/api.hpp"
#include "nnsmc/model/dynamics.hpp"
#include "nnsmc/plant/plant_spec.hpp"
#include "nnsmc/plant/integrators.hpp"

namespace nnsmc {

class NNSMC_API Plant {
 public:
  explicit Plant(const PlantSpec& spec);

  // Plant.load_payload and PayloadAttachment.loaded: the carrying body plus the payload's inertia.
  void load_payload(double mass);

  // The payload changes due at control period k, from the change after `next` on; returns the
  // index of the next change still ahead.
  size_t load_payload_at_step(long k, size_t next);

  double mass() const { return mass_; }

  // The joint friction the plant subtracts (its spec's).
  const JointFriction& friction() const { return spec_.friction; }

  // qddot = M^-1 (tau - tau_f - C v - G) with the loaded payload [rad/s^2]; with `held` the
  // Coulomb term uses that sign instead of sign(v) (a Jacobian, rosenbrock.hpp).
  void accel(const Vector& q, const Vector& v, const Vector& tau, Vector& out, const Vector* held = nullptr);

 private:
  const PlantSpec& spec_;
  Model model_;  // this run's copy: its payload body changes during the run
  Dynamics dynamics_;
  Inertia body_;
  Vector tau_;
  double mass_ = 0.0;
  bool has_friction_ = false;
};

struct HydraulicLog;

// Plant.start, hold and advance of plant.py for torque sources: the actuator limits, the torque
// held over the control period, `substeps` RK4 steps. The sampled loop's other drive is the
// HydraulicPlant of plant/hydraulics/hydraulic_plant.hpp.
class NNSMC_API TorqueSources {
 public:
  TorqueSources(Plant& plant, const ActuatorSpec& actuators, int n);

  void start() { tau_.setZero(); }

  const Vector& hold(const Vector& tau_cmd, double dt);

  void record(HydraulicLog&, long) const {}  // no extra signals

  bool advance(double t, Vector& q, Vector& v, double dt, int substeps, StepFailure&);

 private:
  Plant& plant_;
  const ActuatorSpec& actuators_;
  Vector tau_;
  JointRK4 rk4_;
};

}  // namespace nnsmc
