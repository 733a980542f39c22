// The run specification's structs of the joint references (sinusoid, piecewise polynomial), with their
// field lists: declarations only, read by the binding layer and the loop. The implementation is
// nnsmc/trajectory/trajectory.hpp.
#pragma once

#include <variant>

#include "nnsmc/api.hpp"
#include "nnsmc/model/robot_model.hpp"

namespace nnsmc {

// The sinusoid's constants as SinusoidalReference.sampler() binds them: speed = amplitude omega,
// curvature = -amplitude omega^2, all computed on the Python side so both engines use the same
// floats.
struct SinusoidSpec {
  Vector offset, amplitude, omega, phase, speed, curvature;
};
NNSMC_FIELDS(SinusoidSpec, offset, amplitude, omega, phase, speed, curvature)

// SplineReference: on piece i, q_d = sum_j c[i][j] s^(degree - j) with s = t - breaks[i]. The
// coefficients of q_d, q_d' and q_d'' are SplineReference's own arrays (its degree padded to at
// least 2), reshaped so that row i * (count per piece) + j holds power (degree - j) of piece i.
struct PiecewisePolynomialSpec {
  Vector breaks;            // [s], strictly increasing, k + 1 entries
  RowMatrix coefficients;   // (k (degree + 1), n)
  RowMatrix velocity;       // (k degree, n)
  RowMatrix acceleration;   // (k (degree - 1), n)
  int degree = 3;

  Eigen::Index pieces() const { return breaks.size() - 1; }
};
NNSMC_FIELDS(PiecewisePolynomialSpec, breaks, coefficients, velocity, acceleration, degree)

// The run's reference: one of the closed set of kinds, each a struct above.
using ReferenceSpec = std::variant<SinusoidSpec, PiecewisePolynomialSpec>;

// The number of joints the reference drives (simulation.cpp, as the two functions below).
NNSMC_API Eigen::Index reference_dof(const ReferenceSpec& r);

// q_d, q_d', q_d'' at time t [s] into `out`.
NNSMC_API void sample_reference(const ReferenceSpec& r, double t, ReferenceSample& out);

// Sizes and order checked once per run, so that sampling needs no checks (std::invalid_argument).
NNSMC_API void check_reference(const ReferenceSpec& r, Eigen::Index n);

}  // namespace nnsmc
