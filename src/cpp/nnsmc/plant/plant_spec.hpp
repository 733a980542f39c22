// The run specification's structs of the true plant, eq. (1): payload, friction, actuators, with their
// field lists: declarations only, read by the binding layer and the loop. The implementation is
// nnsmc/plant/plant.hpp.
#pragma once

#include <vector>

#include "nnsmc/plant/actuators_spec.hpp"
#include "nnsmc/model/robot_model.hpp"

namespace nnsmc {

// Where the payload sits, per kg, in the joint that carries it (model/robot.py).
struct PayloadAttachment {
  int joint = 0;
  Eigen::Vector3d lever = Eigen::Vector3d::Zero();           // centre of mass in the joint frame [m]
  Eigen::Matrix3d inertia_per_kg = Eigen::Matrix3d::Zero();  // [m^2]
};
NNSMC_FIELDS(PayloadAttachment, joint, lever, inertia_per_kg)

// PayloadSchedule.changes, the one rule, computed in Python: from control period steps[i] on the
// plant carries masses[i] [kg].
struct PayloadChanges {
  std::vector<long> steps;
  std::vector<double> masses;
};
NNSMC_FIELDS(PayloadChanges, steps, masses)

// tau_f = f1 qdot + f2 sign(qdot) (plant/plant.py).
struct JointFriction {
  Vector viscous, coulomb;  // f1 [N m s/rad], f2 [N m]
};
NNSMC_FIELDS(JointFriction, viscous, coulomb)

struct PlantSpec {
  ModelHandle robot;  // the payload-free robot
  PayloadAttachment attachment;
  PayloadChanges changes;
  JointFriction friction;
  ActuatorSpec actuators;
};
NNSMC_FIELDS(PlantSpec, robot, attachment, changes, friction, actuators)

}  // namespace nnsmc
