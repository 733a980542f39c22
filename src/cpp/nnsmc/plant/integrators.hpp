// One-step schemes on (q, qdot) for qddot = accel(t, q, qdot). Twin of plant/integrators.py:
// classical RK4 (fixed step) and Dormand-Prince 5(4) with FSAL, error-per-step control and, where
// nothing jumps at a control instant, steps across it and its dense output there
// (plant/dormand_prince.py).
#pragma once

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "nnsmc/plant/integrators_spec.hpp"
#include "nnsmc/plant/function_ref.hpp"

namespace nnsmc {

// accel(t, q, v, a): a = qddot [rad/s^2] at time t [s] and state (q, v).
using Accel = function_ref<void(double, const Vector&, const Vector&, Vector&)>;

// The error-per-step control of the adaptive methods (DP45 and ROS2), twin of
// integrators.ErrorControlledIntegrator: `exponent` is -1 / (order of the error estimate + 1).
struct StepControl {
  const ErrorControlSpec& spec;
  double exponent;

  // The step to try with `remaining` [s] left to the control instant; true if it ends there.
  static bool fit(double& h, double remaining) {
    if (h >= remaining * (1.0 - 1e-12)) {
      h = remaining;
      return true;
    }
    if (h > 0.5 * remaining) h = 0.5 * remaining;
    return false;
  }

  // Record an accepted step h (`wanted` before fitting it); the next step.
  double accepted(IntegrationStats& stats, double h, double wanted, double norm, int rejections) const {
    ++stats.accepted;
    stats.smallest_step = std::min(stats.smallest_step, h);
    stats.largest_step = std::max(stats.largest_step, h);
    double factor = norm == 0.0 ? spec.max_factor
                                : std::min(spec.max_factor,
                                           std::max(spec.min_factor, spec.safety * std::pow(norm, exponent)));
    if (rejections) factor = std::min(factor, 1.0);
    // A step shortened to reach the control instant says little about the step allowed.
    double h_next = h * factor;
    if (h < wanted && factor >= 1.0) h_next = std::max(h_next, wanted);
    return std::min(h_next, spec.max_step);
  }

  // Record a rejected step h; the step to try instead.
  double rejected(IntegrationStats& stats, double h, double norm) const {
    ++stats.rejected;
    return h * (std::isfinite(norm) ? std::max(spec.min_factor, spec.safety * std::pow(norm, exponent))
                                    : spec.min_factor);
  }

  bool gives_up(double h, int rejections) const {
    return h < spec.min_step || rejections >= spec.max_rejections;
  }
};

// Workspace of the RK4 step: q, v at t are read; q_next, v_next written.
struct RK4 {
  Vector a1, a2, a3, a4, v2, v3, v4, q_stage;
  explicit RK4(int n) : a1(n), a2(n), a3(n), a4(n), v2(n), v3(n), v4(n), q_stage(n) {}

  // One step of size h from (q, v) at t into (q, v); a1 = accel(t, q, v) given when have_a1.
  void step(Accel accel, double t, Vector& q, Vector& v, double h, const Vector* a1_given) {
    const double half = 0.5 * h;
    if (a1_given) a1 = *a1_given; else accel(t, q, v, a1);
    v2 = v + half * a1;
    q_stage = q + half * v;
    accel(t + half, q_stage, v2, a2);
    v3 = v + half * a2;
    q_stage = q + half * v2;
    accel(t + half, q_stage, v3, a3);
    v4 = v + h * a3;
    q_stage = q + h * v3;
    accel(t + h, q_stage, v4, a4);
    const double sixth = h / 6.0;
    q += sixth * (v + 2.0 * (v2 + v3) + v4);
    v += sixth * (a1 + 2.0 * (a2 + a3) + a4);
  }
};

// RK4 with a fixed step that divides the control period (integrators.FixedStepRK4).
class FixedStepRK4 {
 public:
  FixedStepRK4(const RK4Spec& spec, int n) : spec_(spec), rk4_(n) {}

  IntegrationStats stats;

  // From t to t_end [s] in equal steps of about spec.step, given a = accel(t, q, v).
  void advance(Accel accel, double t, double t_end, Vector& q, Vector& v, const Vector& a) {
    const long count = std::max(1L, static_cast<long>(std::nearbyint((t_end - t) / spec_.step)));
    const double h = (t_end - t) / count;
    for (long i = 0; i < count; ++i) rk4_.step(accel, t + i * h, q, v, h, i == 0 ? &a : nullptr);
    ++stats.restarts;
    stats.accepted += count;
    stats.evaluations += 4 * count - 1;
    stats.smallest_step = std::min(stats.smallest_step, h);
    stats.largest_step = std::max(stats.largest_step, h);
  }

 private:
  const RK4Spec& spec_;
  RK4 rk4_;
};

// Dormand & Prince (1980), Hairer, Norsett & Wanner, Solving ODEs I, Table 5.2.
struct DP45Tableau {
  static constexpr double c[7] = {0.0, 1.0 / 5, 3.0 / 10, 4.0 / 5, 8.0 / 9, 1.0, 1.0};
  static constexpr double a[6][6] = {
      {1.0 / 5},
      {3.0 / 40, 9.0 / 40},
      {44.0 / 45, -56.0 / 15, 32.0 / 9},
      {19372.0 / 6561, -25360.0 / 2187, 64448.0 / 6561, -212.0 / 729},
      {9017.0 / 3168, -355.0 / 33, 46732.0 / 5247, 49.0 / 176, -5103.0 / 18656},
      {35.0 / 384, 0.0, 500.0 / 1113, 125.0 / 192, -2187.0 / 6784, 11.0 / 84}};
  static constexpr double e[7] = {-71.0 / 57600, 0.0, 71.0 / 16695, -71.0 / 1920,
                                  17253.0 / 339200, -22.0 / 525, 1.0 / 40};
  // The dense output's last coefficient (Hairer's DOPRI5; runge_kutta.DP45_D).
  static constexpr double d[7] = {-12715105075.0 / 11282082432, 0.0, 87487479700.0 / 32700410799,
                                  -10690763975.0 / 1880347072, 701980252875.0 / 199316789632,
                                  -1453857185.0 / 822651844, 69997945.0 / 29380423};
};

class DormandPrince45 {
 public:
  DormandPrince45(const DormandPrinceSpec& spec, int n)
      : spec_(spec.control), n_(n), stages_(7, 2 * n), dense_(5, 2 * n), y_(2 * n), y_i_(2 * n), scale_(2 * n),
        ratio_(2 * n), q_(n), v_(n), a_(n), atol_(2 * n) {
    at_jumps_ = spec.restart == DormandPrinceRestart::AT_JUMPS;
    atol_.head(n).setConstant(spec_.atol_q);
    atol_.tail(n).setConstant(spec_.atol_v);
    h_ = spec_.first_step;
  }

  IntegrationStats stats;

  // Whether to restart at a control instant where the closed loop jumps (`jump`) or not.
  bool restarts(bool jump) const { return jump || !at_jumps_; }

  // Integrate from t to t_end [s]; (q, v) updated in place. `restart`: start from (q, v) and
  // a = accel(t, q, v); else carry on from the state and last stage the previous call left, at or after
  // t (q, v, a not read). No step crosses stop_at >= t_end [s], where one ends exactly; a state at
  // t_end that no step ends at is the dense output's. Returns false and fills `failure` when the
  // step fell below min_step or was rejected max_rejections times.
  bool advance(Accel accel, double t, double t_end, Vector& q, Vector& v, const Vector& a, bool restart,
               double stop_at, StepFailure& failure) {
    using T = DP45Tableau;
    const int n = n_;
    if (restart || !started_) {
      y_ << q, v;
      stages_.row(0).head(n) = v.transpose();
      stages_.row(0).tail(n) = a.transpose();
      ++stats.restarts;
      started_ = true;
    } else {
      t = t_;
    }
    double h = std::min(h_ > 0.0 ? h_ : stop_at - t, spec_.max_step);
    int rejections = 0;
    while (t < t_end) {
      const double wanted = h;
      const bool last = StepControl::fit(h, stop_at - t);
      for (int i = 1; i <= 6; ++i) {
        for (int j = 0; j < 2 * n; ++j) {
          double sum = 0.0;
          for (int k = 0; k < i; ++k) sum += T::a[i - 1][k] * stages_(k, j);
          y_i_[j] = y_[j] + h * sum;
        }
        q_ = y_i_.head(n);
        v_ = y_i_.tail(n);
        stages_.row(i).head(n) = v_.transpose();
        accel(t + T::c[i] * h, q_, v_, a_);
        stages_.row(i).tail(n) = a_.transpose();
      }
      stats.evaluations += 6;
      double squares = 0.0;
      for (int j = 0; j < 2 * n; ++j) {
        double error = 0.0;
        for (int k = 0; k < 7; ++k) error += T::e[k] * stages_(k, j);
        scale_[j] = atol_[j] + spec_.rtol * std::max(std::abs(y_[j]), std::abs(y_i_[j]));
        ratio_[j] = (h * error) / scale_[j];
        squares += ratio_[j] * ratio_[j];
      }
      const double norm = std::sqrt(squares / (2 * n));
      if (norm <= 1.0) {  // NaN is rejected
        const double h_next = control_.accepted(stats, h, wanted, norm, rejections);
        const double t_new = last ? stop_at : t + h;
        if (t_new > t_end) dense_output(t, h);  // the step crosses the instant
        t = t_new;
        y_ = y_i_;
        stages_.row(0) = stages_.row(6);
        h = h_next;
        rejections = 0;
        continue;
      }
      ++rejections;
      const double tried = h;
      h = control_.rejected(stats, h, norm);
      if (control_.gives_up(h, rejections)) {
        failure = StepFailure{t, tried, h, norm, rejections, y_, ratio_, stages_};
        return false;
      }
    }
    h_ = h;
    t_ = t;
    if (t > t_end) {
      interpolate((t_end - dense_start_) / dense_step_, y_i_);
      q = y_i_.head(n);
      v = y_i_.tail(n);
    } else {
      q = y_.head(n);
      v = y_.tail(n);
    }
    return true;
  }

 private:
  // The dense output's coefficients of the accepted step of size h from (t, y_) to y_i_, as
  // runge_kutta.dp45_dense_output.
  void dense_output(double t, double h) {
    using T = DP45Tableau;
    for (int j = 0; j < 2 * n_; ++j) {
      const double change = y_i_[j] - y_[j];
      const double start_slope = h * stages_(0, j) - change;
      double sum = 0.0;
      for (int k = 0; k < 7; ++k) sum += T::d[k] * stages_(k, j);
      dense_(0, j) = y_[j];
      dense_(1, j) = change;
      dense_(2, j) = start_slope;
      dense_(3, j) = change - h * stages_(6, j) - start_slope;
      dense_(4, j) = h * sum;
    }
    dense_start_ = t;
    dense_step_ = h;
  }

  // The state at the fraction theta of the step with dense output dense_ (runge_kutta.dp45_interpolate).
  void interpolate(double theta, Vector& y) const {
    const double rest = 1.0 - theta;
    for (int j = 0; j < 2 * n_; ++j)
      y[j] = dense_(0, j) +
             theta * (dense_(1, j) + rest * (dense_(2, j) + theta * (dense_(3, j) + rest * dense_(4, j))));
  }

  const ErrorControlSpec& spec_;
  StepControl control_{spec_, -0.2};
  int n_;
  bool at_jumps_ = false, started_ = false;
  RowMatrix stages_, dense_;
  Vector y_, y_i_, scale_, ratio_, q_, v_, a_, atol_;
  double h_ = 0.0, t_ = 0.0, dense_start_ = 0.0, dense_step_ = 0.0;
};

}  // namespace nnsmc
