// The joints the generator instantiates Pinocchio's algorithms for: the 1-DoF revolute and
// prismatic joints that nnsmc-pin supports (model/loading.py), about the three axes or an unaligned
// one. Pinocchio's default collection has 25 joint types (composite and mimic among them); each
// algorithm on casadi::SX is instantiated for every alternative of the collection's variant, which
// set the package's build cost (3.5 GB and 47 s for aba, rnea and crba in one unit, against 1.35 GB
// and 10 s with these 8; docs/guides/development.md). A model with another joint (helical, say) is refused
// by name before any generation (generated_dynamics.py), and its runs call Pinocchio's generic
// algorithms instead. The model crosses from Python as plain arrays (ModelStructure): no Boost
// serialization, whose templates cost this unit 0.9 GB and 9 s.
//
// Pinocchio's model and data look for mimic joints with boost::get<JointModelMimic>, which a strict
// get refuses to compile on a variant without that type: the generator is built with Boost's
// relaxed get (a null pointer for a type the variant does not hold) and with -DNDEBUG, as the
// algorithms' mimic asserts name the type too (CMakeLists.txt).
#pragma once

#if !defined(BOOST_VARIANT_USE_RELAXED_GET_BY_DEFAULT) || !defined(NDEBUG)
#error "the generator's joint collection needs -DBOOST_VARIANT_USE_RELAXED_GET_BY_DEFAULT -DNDEBUG"
#endif

#include <pinocchio/multibody/joint.hpp>
#include <pinocchio/multibody/model.hpp>
#include <stdexcept>
#include <string>
#include <vector>

namespace nnsmc::codegen {

template <typename _Scalar, int _Options>
struct ArmJointCollectionTpl {
  typedef _Scalar Scalar;
  static constexpr int Options = _Options;

  typedef pinocchio::JointModelRevoluteTpl<Scalar, Options, 0> JointModelRX;
  typedef pinocchio::JointModelRevoluteTpl<Scalar, Options, 1> JointModelRY;
  typedef pinocchio::JointModelRevoluteTpl<Scalar, Options, 2> JointModelRZ;
  typedef pinocchio::JointModelRevoluteUnalignedTpl<Scalar, Options> JointModelRevoluteUnaligned;
  typedef pinocchio::JointModelPrismaticTpl<Scalar, Options, 0> JointModelPX;
  typedef pinocchio::JointModelPrismaticTpl<Scalar, Options, 1> JointModelPY;
  typedef pinocchio::JointModelPrismaticTpl<Scalar, Options, 2> JointModelPZ;
  typedef pinocchio::JointModelPrismaticUnalignedTpl<Scalar, Options> JointModelPrismaticUnaligned;
  typedef boost::variant<JointModelRX, JointModelRY, JointModelRZ, JointModelRevoluteUnaligned, JointModelPX,
                         JointModelPY, JointModelPZ, JointModelPrismaticUnaligned>
      JointModelVariant;

  typedef pinocchio::JointDataRevoluteTpl<Scalar, Options, 0> JointDataRX;
  typedef pinocchio::JointDataRevoluteTpl<Scalar, Options, 1> JointDataRY;
  typedef pinocchio::JointDataRevoluteTpl<Scalar, Options, 2> JointDataRZ;
  typedef pinocchio::JointDataRevoluteUnalignedTpl<Scalar, Options> JointDataRevoluteUnaligned;
  typedef pinocchio::JointDataPrismaticTpl<Scalar, Options, 0> JointDataPX;
  typedef pinocchio::JointDataPrismaticTpl<Scalar, Options, 1> JointDataPY;
  typedef pinocchio::JointDataPrismaticTpl<Scalar, Options, 2> JointDataPZ;
  typedef pinocchio::JointDataPrismaticUnalignedTpl<Scalar, Options> JointDataPrismaticUnaligned;
  typedef boost::variant<JointDataRX, JointDataRY, JointDataRZ, JointDataRevoluteUnaligned, JointDataPX,
                         JointDataPY, JointDataPZ, JointDataPrismaticUnaligned>
      JointDataVariant;
};

using ArmModel = pinocchio::ModelTpl<double, 0, ArmJointCollectionTpl>;

// The joint types of the collection by their Pinocchio short names (JointModel::shortname()).
inline std::vector<std::string> joint_kinds() {
  return {"JointModelRX", "JointModelRY", "JointModelRZ", "JointModelRevoluteUnaligned",
          "JointModelPX", "JointModelPY", "JointModelPZ", "JointModelPrismaticUnaligned"};
}

// The joint of type `kind` (one of joint_kinds()); `axis` is read by the unaligned ones only.
inline ArmModel::JointModel arm_joint(const std::string& kind, const Eigen::Vector3d& axis) {
  using C = ArmJointCollectionTpl<double, 0>;
  if (kind == "JointModelRX") return C::JointModelRX();
  if (kind == "JointModelRY") return C::JointModelRY();
  if (kind == "JointModelRZ") return C::JointModelRZ();
  if (kind == "JointModelRevoluteUnaligned") return C::JointModelRevoluteUnaligned(axis);
  if (kind == "JointModelPX") return C::JointModelPX();
  if (kind == "JointModelPY") return C::JointModelPY();
  if (kind == "JointModelPZ") return C::JointModelPZ();
  if (kind == "JointModelPrismaticUnaligned") return C::JointModelPrismaticUnaligned(axis);
  throw std::invalid_argument("the generator covers no joint of type " + kind +
                              " (1-DoF revolute and prismatic joints only)");
}

// What the generated algorithms read of a model besides its bodies' inertias (the code's inputs):
// per joint its parent, type, axis (unaligned types) and placement in its parent, row by row; the
// armature per degree of freedom; the gravity, linear then angular.
struct ModelStructure {
  std::vector<long> parents;
  std::vector<std::string> kinds;
  std::vector<double> axes;          // 3 per joint
  std::vector<double> rotations;     // 9 per joint, row-major
  std::vector<double> translations;  // 3 per joint
  std::vector<double> armature;      // nv
  std::vector<double> gravity;       // 6
};

// The model of `structure` in the arm collection, built joint by joint. std::invalid_argument for
// an unknown joint type, a parent that is not an earlier joint, or arrays of the wrong sizes.
inline ArmModel arm_model(const ModelStructure& structure) {
  const std::size_t n = structure.parents.size();
  if (structure.kinds.size() != n || structure.axes.size() != 3 * n || structure.rotations.size() != 9 * n ||
      structure.translations.size() != 3 * n || structure.gravity.size() != 6)
    throw std::invalid_argument("the model structure's arrays do not fit its " + std::to_string(n) + " joints");
  ArmModel arm;
  for (std::size_t j = 0; j < n; ++j) {
    if (structure.parents[j] < 0 || structure.parents[j] > static_cast<long>(j))
      throw std::invalid_argument("joint " + std::to_string(j + 1) + " has parent " +
                                  std::to_string(structure.parents[j]) + ", not an earlier joint");
    const Eigen::Vector3d axis = Eigen::Map<const Eigen::Vector3d>(&structure.axes[3 * j]);
    const Eigen::Matrix3d rotation = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(&structure.rotations[9 * j]);
    const Eigen::Vector3d translation = Eigen::Map<const Eigen::Vector3d>(&structure.translations[3 * j]);
    arm.addJoint(static_cast<pinocchio::JointIndex>(structure.parents[j]), arm_joint(structure.kinds[j], axis),
                 pinocchio::SE3(rotation, translation), "joint" + std::to_string(j + 1));
  }
  if (structure.armature.size() != static_cast<std::size_t>(arm.nv))
    throw std::invalid_argument("the armature has " + std::to_string(structure.armature.size()) + " entries for " +
                                std::to_string(arm.nv) + " degrees of freedom");
  arm.armature = Eigen::Map<const Eigen::VectorXd>(structure.armature.data(), arm.nv);
  arm.gravity = pinocchio::Motion(Eigen::Map<const Eigen::Matrix<double, 6, 1>>(structure.gravity.data()));
  return arm;
}

}  // namespace nnsmc::codegen
