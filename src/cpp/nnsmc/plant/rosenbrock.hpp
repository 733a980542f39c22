// The second-order Rosenbrock-W method ROS2 (Verwer, Spee, Blom & Hundsdorfer 1999) with error
// control and a finite-difference Jacobian, friction sign held. Twin of plant/rosenbrock.py:
//   W k1 = f(t, y),  W k2 = f(t + h, y + h k1) - 2 k1,  y_new = y + 3/2 h k1 + 1/2 h k2,
//   W = I - gamma h J,  gamma = 1 + 1/sqrt(2),  error estimate h/2 (k1 + k2).
#pragma once

#include <algorithm>
#include <cmath>

#include "nnsmc/plant/function_ref.hpp"
#include "nnsmc/plant/integrators.hpp"

namespace nnsmc {

// Gaussian elimination with partial pivoting, P A = L U, in place: rosenbrock.lu_factor's
// operations in its order, so both engines solve bit for bit alike (LAPACK's and Eigen's LU
// order theirs differently).
inline void lu_factor(Matrix& lu, Eigen::VectorXi& pivots) {
  const Eigen::Index size = lu.rows();
  for (Eigen::Index k = 0; k < size; ++k) {
    Eigen::Index p = k;
    for (Eigen::Index i = k + 1; i < size; ++i)
      if (std::abs(lu(i, k)) > std::abs(lu(p, k))) p = i;  // the first largest, as numpy.argmax
    pivots[k] = static_cast<int>(p);
    if (p != k) lu.row(k).swap(lu.row(p));
    for (Eigen::Index i = k + 1; i < size; ++i) lu(i, k) /= lu(k, k);
    for (Eigen::Index i = k + 1; i < size; ++i)
      for (Eigen::Index j = k + 1; j < size; ++j) lu(i, j) -= lu(i, k) * lu(k, j);
  }
}

// x with A x = b from lu_factor's factors, column by column (rosenbrock.lu_solve).
inline void lu_solve(const Matrix& lu, const Eigen::VectorXi& pivots, Vector& x) {
  const Eigen::Index size = x.size();
  for (Eigen::Index k = 0; k < size; ++k)  // x <- P b: the row swaps in the order they were made
    if (pivots[k] != k) std::swap(x[k], x[pivots[k]]);
  for (Eigen::Index k = 0; k < size; ++k)  // L y = P b, L unit lower triangular
    for (Eigen::Index i = k + 1; i < size; ++i) x[i] -= lu(i, k) * x[k];
  for (Eigen::Index k = size - 1; k >= 0; --k) {
    x[k] /= lu(k, k);
    for (Eigen::Index i = 0; i < k; ++i) x[i] -= lu(i, k) * x[k];
  }
}

// accel(t, q, v, a, sign): sign nullptr for the true plant, else the Coulomb sign to hold.
using HeldAccel = function_ref<void(double, const Vector&, const Vector&, Vector&, const Vector*)>;

class Rosenbrock2 {
 public:
  static inline const double gamma = 1.0 + 1.0 / std::sqrt(2.0);  // as Python's ROS2_GAMMA

  Rosenbrock2(const Rosenbrock2Spec& spec, int n)
      : spec_(spec.control), jacobian_every_(spec.jacobian_every), n_(n), jacobian_(Matrix::Zero(2 * n, 2 * n)), lu_(2 * n, 2 * n), pivots_(2 * n), y_(2 * n), f0_(2 * n), k1_(2 * n),
        k2_(2 * n), y1_(2 * n), f1_(2 * n), y_new_(2 * n), ratio_(2 * n), atol_(2 * n), y_j_(2 * n),
        sign_(n), a_(n), q_(n), v_(n), base_(n) {
    atol_.head(n).setConstant(spec_.atol_q);
    atol_.tail(n).setConstant(spec_.atol_v);
    h_ = spec_.first_step;
  }

  IntegrationStats stats;

  bool advance(HeldAccel accel, double t, double t_end, Vector& q, Vector& v, const Vector& a,
               double payload, StepFailure& failure) {
    const int n = n_;
    y_ << q, v;
    f0_ << v, a;
    ++stats.restarts;
    if (!has_jacobian_ || age_ >= jacobian_every_ || payload != payload_) {
      refresh(accel, t, a);
      payload_ = payload;
    }
    ++age_;
    double h = control_.first(h_, t_end - t);
    int rejections = 0;
    while (true) {
      const double wanted = h;
      const bool last = StepControl::fit(h, t_end - t);
      factor(h);
      k1_ = f0_;
      lu_solve(lu_, pivots_, k1_);
      y1_ = y_ + h * k1_;
      q_ = y1_.head(n);
      v_ = y1_.tail(n);
      accel(t + h, q_, v_, a_, nullptr);
      f1_ << v_, a_;
      k2_ = f1_ - 2.0 * k1_;
      lu_solve(lu_, pivots_, k2_);
      ++stats.evaluations;
      y_new_ = y_ + (1.5 * h) * k1_ + (0.5 * h) * k2_;
      y1_ = (0.5 * h) * (k1_ + k2_);  // the error estimate (y1_ is free again)
      const double norm = error_norm(y1_, y_, y_new_, atol_, spec_.rtol, 2 * n, ratio_);
      if (norm <= 1.0) {  // NaN is rejected
        record_accepted(stats, h);
        const double h_next = control_.accepted(h, wanted, norm, rejections);
        t = last ? t_end : t + h;
        y_ = y_new_;
        h = h_next;
        if (last) {
          h_ = h;
          q = y_.head(n);
          v = y_.tail(n);
          return true;
        }
        q_ = y_.head(n);
        v_ = y_.tail(n);
        accel(t, q_, v_, a_, nullptr);
        ++stats.evaluations;
        f0_ << v_, a_;
        rejections = 0;
        continue;
      }
      ++rejections;
      const double tried = h;
      ++stats.rejected;
      h = control_.rejected(h, norm);
      if (gives_up(spec_, h, rejections)) {
        failure = StepFailure{t, tried, h, norm, rejections, y_, ratio_, RowMatrix()};
        return false;
      }
      if (rejections == 1) {  // a fresh Jacobian before trying again
        a_ = f0_.tail(n);
        refresh(accel, t, a_);
      }
    }
  }

 private:
  // Forward differences of (q, v) -> (v, accel) at (t, y_), the friction sign held at sign(v).
  void refresh(HeldAccel accel, double t, const Vector& a) {
    const int n = n_;
    base_ = a;  // `a` may alias a_, which the evaluations below overwrite
    for (int i = 0; i < n; ++i) sign_[i] = sign(y_[n + i]);
    jacobian_.setZero();
    jacobian_.topRightCorner(n, n).setIdentity();
    for (int j = 0; j < 2 * n; ++j) {
      const double delta = 1.4901161193847656e-08 * std::max(1.0, std::abs(y_[j]));
      y_j_ = y_;
      y_j_[j] += delta;
      q_ = y_j_.head(n);
      v_ = y_j_.tail(n);
      accel(t, q_, v_, a_, &sign_);
      jacobian_.block(n, j, n, 1) = (a_ - base_) / delta;
    }
    stats.evaluations += 2 * n;
    has_jacobian_ = true;
    age_ = 0;
    factored_ = false;
  }

  // LU of W = I - gamma h J, kept while J and h (to 1e-9) do not change (Rosenbrock2._lu).
  void factor(double h) {
    if (factored_ && !(std::abs(h - factored_h_) > 1e-9 * factored_h_)) return;
    lu_ = Matrix::Identity(2 * n_, 2 * n_) - (gamma * h) * jacobian_;
    lu_factor(lu_, pivots_);
    factored_h_ = h;
    factored_ = true;
  }

  const ErrorControlSpec& spec_;
  int jacobian_every_;
  StepControl control_{step_control_of(spec_), -0.5, spec_.max_step};
  int n_;
  Matrix jacobian_;
  Matrix lu_;
  Eigen::VectorXi pivots_;
  Vector y_, f0_, k1_, k2_, y1_, f1_, y_new_, ratio_, atol_, y_j_, sign_, a_, q_, v_, base_;
  double h_ = 0.0, factored_h_ = 0.0;
  int age_ = 0;
  double payload_ = -1.0;  // the payload mass [kg] of the Jacobian
  bool has_jacobian_ = false, factored_ = false;
};

}  // namespace nnsmc
