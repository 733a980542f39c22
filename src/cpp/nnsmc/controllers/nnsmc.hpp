// Neural-network sliding mode control, Sections 3.2-3.3. Twin of controllers/nnsmc.py; its spec is
// nnsmc_spec.hpp.
#pragma once

#include "nnsmc/controllers/nnsmc_spec.hpp"
#include "nnsmc/controllers/adaptation.hpp"
#include "nnsmc/controllers/computed_torque.hpp"
#include "nnsmc/controllers/controller.hpp"
#include "nnsmc/controllers/sensitivity.hpp"

namespace nnsmc {

class NNSMC final : public Controller {
 public:
  bool torque_jumps() const override { return true; }  // the weights step
  NNSMC(const NNSMCSpec& spec, ModelHandle nominal)
      : spec_(spec),
        dynamics_(nominal),
        adaptation_(spec.adaptation, nominal->nv()),
        sensitivity_(spec.sensitivity, nominal),
        W_(spec.weights),
        n_(nominal->nv()),
        lambda_eqv_(n_), difference_(n_), edot_(n_), s_(n_), a_(n_), tanh_s_(n_), e_(n_),
        S_(n_), f_(Vector::Zero(n_)) {}

  void torque(double, const Vector& q, const Vector& v, const ReferenceSample& ref,
              Vector& tau) override {
    lambda_eqv_ = W_.row(0).cwiseQuotient(W_.row(1)).transpose();  // Eq. (41)
    // v - q_s' = e' + lambda_eqv e, and s = lambda2 (e' + lambda_eqv e), eq. (19), (41).
    slope_surface(lambda_eqv_, q, v, ref, difference_, edot_);
    s_ = W_.row(1).transpose().cwiseProduct(difference_);
    a_ = ref.a - lambda_eqv_.cwiseProduct(edot_);
    dynamics_.with_difference(q, v, difference_, a_, tau);
    tanh_into(s_, tanh_s_);
    tau -= W_.row(2).transpose().cwiseProduct(s_);  // Eq. (22)-(23)
    tau -= W_.row(3).transpose().cwiseProduct(tanh_s_);
    tau -= W_.row(4).transpose() * spec_.offset_input;
  }

  void update(double, const Vector& q, const Vector& v, const ReferenceSample& ref,
              const Vector& tau) override {
    sensitivity_.sensitivity(q, S_);
    e_ = q - ref.q;
    edot_ = v - ref.v;
    if (spec_.adaptation.full_gradient) dynamics_.slope_feedforward(q, v, e_, edot_, f_);
    adaptation_.step(W_, e_, edot_, S_, spec_.offset_input, f_);  // Eq. (35)-(39)
    sensitivity_.observe(q, tau);
  }

  // lambda1, lambda2, k1, k2, k3, lambda_eqv: (6, n), row-major.
  int gain_width() const override { return 6 * n_; }
  void log_gains(double* row) const override {
    Eigen::Map<RowMatrix>(row, 5, n_) = W_;
    Eigen::Map<Eigen::RowVectorXd>(row + 5 * n_, n_) = W_.row(0).cwiseQuotient(W_.row(1));
  }

  NNSMCState final_state() const {
    NNSMCState state{W_, adaptation_.mean_square()};
    sensitivity_.save(state);
    return state;
  }
  void restore(const NNSMCState& state) {
    check_restored("NNSMCState.weights", state.weights, 5, n_);
    check_restored("NNSMCState.mean_square", state.mean_square, 5, n_);
    sensitivity_.check(state);
    const AdaptationSpec& box = spec_.adaptation;
    for (Eigen::Index r = 0; r < 5; ++r)
      for (Eigen::Index i = 0; i < n_; ++i) {
        // Within the weight box, lambda2 > 0 (lambda_eqv = lambda1 / lambda2), a mean square >= 0.
        check_restored_within("NNSMCState.weights", r, i, state.weights(r, i), box.lower(r, i), box.upper(r, i));
        if (r == 1) check_restored_within("NNSMCState.weights", r, i, state.weights(r, i), 0.0, box.upper(r, i), true);
        check_restored_within("NNSMCState.mean_square", r, i, state.mean_square(r, i), 0.0,
                              std::numeric_limits<double>::infinity());
      }
    W_ = state.weights;
    adaptation_.restore(state.mean_square);
    sensitivity_.restore(state);
  }

 private:
  const NNSMCSpec& spec_;
  ComputedTorque dynamics_;
  Adaptation adaptation_;
  Sensitivity sensitivity_;
  RowMatrix W_;
  int n_;
  Vector lambda_eqv_, difference_, edot_, s_, a_, tanh_s_, e_, S_, f_;
};

}  // namespace nnsmc
