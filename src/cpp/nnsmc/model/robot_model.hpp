// Shared types of the kernel, and the immutable Pinocchio model handle (twin of model/robot.py).
#pragma once

#include <memory>
#include <string>

#include <Eigen/Dense>
#include <pinocchio/multibody/data.hpp>
#include <pinocchio/multibody/model.hpp>

#include "nnsmc/api.hpp"
#include "nnsmc/fields.hpp"

namespace nnsmc {

using Vector = Eigen::VectorXd;
using Matrix = Eigen::MatrixXd;
using RowMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using Model = pinocchio::Model;
using Data = pinocchio::Data;
using Inertia = pinocchio::Inertia;

// An immutable robot model: the Pinocchio model, and a copy of it without gravity for the
// polarization identity of computed_torque.hpp. Shared read-only by every run and thread of a
// batch; each run owns its pinocchio::Data.
// The closed set of the rigid-body terms a model evaluates by, named as
// generated_dynamics.RigidBodyTerms's members: Pinocchio's algorithms generated for the model (every
// model carries its library), or its generic algorithms. Here, with the model, so that a run
// (simulation/) and a controller step (controllers/) both name it.
enum class RigidBodyTerms : int { PINOCCHIO = 0, GENERATED = 1 };

class GeneratedLibrary;

struct NNSMC_API RobotModel {
  Model model;
  Model model_no_gravity;
  // The model's generated dynamics (model/generated.hpp), or null: Pinocchio's algorithms. Set
  // once by use_generated, before any run reads the model.
  std::shared_ptr<const GeneratedLibrary> generated;
  Vector parameters;  // the bodies' inertial parameters, 10 per joint (the generated code's input)
  std::string text;   // the text it was read from, which a record file writes (realtime/record_file.hpp)

  // From the text of Python's pin.Model.saveToString() (Boost serialization, in model.cpp: the
  // archive code is the costliest part of the build after the algorithms).
  explicit RobotModel(const std::string& serialized);

  // Evaluate this model by `library` (generated for this model's structure).
  void use_generated(std::shared_ptr<const GeneratedLibrary> library) { generated = std::move(library); }
  int nv() const { return model.nv; }
};

using ModelHandle = std::shared_ptr<RobotModel>;  // shared read-only

inline double sign(double x) { return (x > 0.0) - (x < 0.0); }  // numpy.sign, sign(0) = 0

// One reference sample q_d, q_d', q_d'' [rad, rad/s, rad/s^2] (twin of trajectory.ReferenceSample).
struct ReferenceSample {
  Vector q, v, a;
  explicit ReferenceSample(int n = 0) : q(n), v(n), a(n) {}
};

}  // namespace nnsmc
