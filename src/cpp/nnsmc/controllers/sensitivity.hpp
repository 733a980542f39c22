// Plant sensitivity dq_i/dtau_i of the NNSMC gradients, eq. (30)-(39). Twin of
// controllers/sensitivity.py.
#pragma once

#include <algorithm>
#include <cmath>
#include <variant>

#include "nnsmc/model/dynamics.hpp"
#include "nnsmc/controllers/controller.hpp"
#include "nnsmc/controllers/sensitivity_spec.hpp"

namespace nnsmc {

class Sensitivity {
 public:
  Sensitivity(const SensitivitySpec& spec, ModelHandle nominal)
      : model_(std::get_if<ModelSensitivitySpec>(&spec)),
        fd_(std::get_if<FiniteDifferenceSensitivitySpec>(&spec)),
        robot_(std::move(nominal)),
        dynamics_(*robot_),
        observed_(fd_ ? fd_->observed : 0) {
    const int n = robot_->nv();
    if (fd_) {
      estimate_ = fd_->estimate;
      q_previous_ = fd_->q_previous;
      tau_previous_ = fd_->tau_previous;
      tau_before_ = fd_->tau_before;
    }
    if (estimate_.size() != n) estimate_ = Vector::Zero(n);
    if (q_previous_.size() != n) q_previous_ = Vector::Zero(n);
    if (tau_previous_.size() != n) tau_previous_ = Vector::Zero(n);
    if (tau_before_.size() != n) tau_before_ = Vector::Zero(n);
  }

  // dq_{k+1,i}/dtau_{k,i} [rad/(N m)] at measured q.
  void sensitivity(const Vector& q, Vector& out) {
    if (fd_) {
      out = estimate_;
    } else {
      out = model_->scale * dynamics_.minverse(q).diagonal();
    }
  }

  // Record the measured q [rad] and the torque tau [N m] applied from now on.
  void observe(const Vector& q, const Vector& tau) {
    if (!fd_) return;
    const FiniteDifferenceSensitivitySpec& spec = *fd_;
    if (observed_ >= 2) {
      for (Eigen::Index i = 0; i < q.size(); ++i) {
        const double dq = q[i] - q_previous_[i];
        const double dtau = tau_previous_[i] - tau_before_[i];
        double ratio;
        if (spec.sign_only)
          ratio = std::abs(dtau) > spec.regularization ? spec.bound * sign(dq * dtau) : 0.0;
        else
          ratio = dq * dtau / (dtau * dtau + spec.regularization_squared);
        if (!std::isfinite(ratio)) ratio = 0.0;
        ratio = std::min(std::max(ratio, 0.0), spec.bound);
        estimate_[i] += spec.smoothing * (ratio - estimate_[i]);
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

  // The inverse of save(), once check() accepted `state` (std::invalid_argument naming the field).
  template <class State>
  void check(const State& state) const {
    const Eigen::Index n = estimate_.size();
    check_restored("NNSMCState.estimate", state.estimate, n, 1);
    check_restored("NNSMCState.q_previous", state.q_previous, n, 1);
    check_restored("NNSMCState.tau_previous", state.tau_previous, n, 1);
    check_restored("NNSMCState.tau_before", state.tau_before, n, 1);
    if (fd_)
      for (Eigen::Index i = 0; i < n; ++i)
        check_restored_within("NNSMCState.estimate", i, 0, state.estimate[i], 0.0, fd_->bound);
    if (state.observed < 0 || state.observed > 2)
      throw std::invalid_argument("NNSMCState.observed is " + std::to_string(state.observed) +
                                  ", expected 0, 1 or 2 (samples seen)");
  }
  template <class State>
  void restore(const State& state) {
    estimate_ = state.estimate;
    q_previous_ = state.q_previous;
    tau_previous_ = state.tau_previous;
    tau_before_ = state.tau_before;
    observed_ = state.observed;
  }

 private:
  const ModelSensitivitySpec* model_;  // one of the two is set: the run's alternative
  const FiniteDifferenceSensitivitySpec* fd_;
  ModelHandle robot_;
  Dynamics dynamics_;
  Vector estimate_, q_previous_, tau_previous_, tau_before_;
  int observed_;
};

}  // namespace nnsmc
