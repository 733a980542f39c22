// The robot model from its text: Pinocchio's Boost serialization, compiled here once.
#include <pinocchio/serialization.hpp>  // Model::loadFromString (Boost text archive)

#include "nnsmc/model.hpp"

namespace nnsmc {

RobotModel::RobotModel(const std::string& serialized) {
  model.loadFromString(serialized);
  model_no_gravity = model;
  model_no_gravity.gravity.setZero();
}

}  // namespace nnsmc
