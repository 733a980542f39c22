// Plant sensitivity dq_i/dtau_i of the NNSMC gradients, eq. (30)-(39). Twin of
// controllers/sensitivity.py.
#pragma once

#include <algorithm>
#include <cmath>

#include "nnsmc/model/dynamics.hpp"
#include "nnsmc/controllers/sensitivity_spec.hpp"

namespace nnsmc {

class Sensitivity {
 public:
  Sensitivity(const SensitivitySpec& spec, ModelHandle nominal)
      : spec_(spec),
        robot_(std::move(nominal)),
        dynamics_(*robot_),
        estimate_(spec.estimate),
        q_previous_(spec.q_previous),
        tau_previous_(spec.tau_previous),
        tau_before_(spec.tau_before),
        observed_(spec.observed) {
    const int n = robot_->nv();
    if (estimate_.size() != n) estimate_ = Vector::Zero(n);
    if (q_previous_.size() != n) q_previous_ = Vector::Zero(n);
    if (tau_previous_.size() != n) tau_previous_ = Vector::Zero(n);
    if (tau_before_.size() != n) tau_before_ = Vector::Zero(n);
  }

  // dq_{k+1,i}/dtau_{k,i} [rad/(N m)] at measured q.
  void sensitivity(const Vector& q, Vector& out) {
    if (spec_.finite_difference) {
      out = estimate_;
    } else {
      out = spec_.scale * dynamics_.minverse(q).diagonal();
    }
  }

  // Record the measured q [rad] and the torque tau [N m] applied from now on.
  void observe(const Vector& q, const Vector& tau) {
    if (!spec_.finite_difference) return;
    if (observed_ >= 2) {
      for (Eigen::Index i = 0; i < q.size(); ++i) {
        const double dq = q[i] - q_previous_[i];
        const double dtau = tau_previous_[i] - tau_before_[i];
        double ratio;
        if (spec_.sign_only)
          ratio = std::abs(dtau) > spec_.regularization ? spec_.bound * sign(dq * dtau) : 0.0;
        else
          ratio = dq * dtau / (dtau * dtau + spec_.regularization_squared);
        if (!std::isfinite(ratio)) ratio = 0.0;
        ratio = std::min(std::max(ratio, 0.0), spec_.bound);
        estimate_[i] += spec_.smoothing * (ratio - estimate_[i]);
      }
    }
    q_previous_ = q;
    tau_before_ = tau_previous_;
    tau_previous_ = tau;
    observed_ = std::min(observed_ + 1, 2);
  }

  // The estimator's state into the fields of the same names (NNSMCState).
  template <class State>
  void save(State& state) const {
    state.estimate = estimate_;
    state.q_previous = q_previous_;
    state.tau_previous = tau_previous_;
    state.tau_before = tau_before_;
    state.observed = observed_;
  }

 private:
  const SensitivitySpec& spec_;
  ModelHandle robot_;
  Dynamics dynamics_;
  Vector estimate_, q_previous_, tau_previous_, tau_before_;
  int observed_;
};

}  // namespace nnsmc
