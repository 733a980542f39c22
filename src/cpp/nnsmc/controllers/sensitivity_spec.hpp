// The run specification's structs of the NNSMC's plant sensitivity dq_i/dtau_i, with their field lists:
// declarations only, read by the binding layer and the loop. The implementation is
// nnsmc/controllers/sensitivity.hpp.
#pragma once

#include <variant>

#include "nnsmc/model/robot_model.hpp"

namespace nnsmc {

// The nominal model's one-step response (sensitivity.ModelSensitivity).
struct ModelSensitivitySpec {
  double scale = 0.0;  // 0.5 dt^2 [s^2]
};
NNSMC_FIELDS(ModelSensitivitySpec, scale)

// The paper's finite-difference ratio (sensitivity.FiniteDifferenceSensitivity): epsilon^2 [N^2 m^2]
// (regularization**2 as Python computes it), epsilon [N m], bound [rad/(N m)], beta, sign_only; and the
// estimator's state at the start of the run.
struct FiniteDifferenceSensitivitySpec {
  double regularization_squared = 0.0, regularization = 0.0, bound = 0.0, smoothing = 1.0;
  bool sign_only = false;
  Vector estimate, q_previous, tau_previous, tau_before;
  int observed = 0;  // samples seen so far (0, 1 or 2 = "at least two")
};
NNSMC_FIELDS(FiniteDifferenceSensitivitySpec, regularization_squared, regularization, bound, smoothing, sign_only,
             estimate, q_previous, tau_previous, tau_before, observed)

// The closed set of the built-in sensitivities.
using SensitivitySpec = std::variant<ModelSensitivitySpec, FiniteDifferenceSensitivitySpec>;

}  // namespace nnsmc
