// The one stepper of the kernel: RK4, the Dormand-Prince 5(4) stages with their error norm, and the
// step-size rule, written once on a first-order system y' = rate(t, y) (runge_kutta.py,
// step_control.py); the arm's integrators step y = (q, qdot) through them (JointRate), and so does
// the hydraulic bench (hydraulic_stepping.cpp). Twin of plant/integrators.py: classical RK4 (fixed
// step) and Dormand-Prince 5(4) with FSAL, error-per-step control and, where nothing jumps at a control
// instant, steps across it and its dense output there (plant/dormand_prince.py).
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "nnsmc/plant/integrators_spec.hpp"
#include "nnsmc/plant/function_ref.hpp"

namespace nnsmc {

// accel(t, q, v, a): a = qddot [rad/s^2] at time t [s] and state (q, v).
using Accel = function_ref<void(double, const Vector&, const Vector&, Vector&)>;

// rate(t, y, ydot): y' of a first-order system at time t [s]; the one form every stepper takes.
using Rate = function_ref<void(double, const Vector&, Vector&)>;

// The one step-size rule (plant/step_control.py: StepControl), of the arm's DP45 and ROS2 and of
// the bench: `exponent` is -1 / (order of the error estimate + 1).
struct StepControl {
  StepControlSpec spec;
  double exponent;
  double max_step = INFINITY;

  // The first step to try: the carried one (> 0), else the interval's length, within max_step.
  double first(double carried, double interval) const {
    return std::min(carried > 0.0 ? carried : interval, max_step);
  }

  // The step to try with `remaining` [s] left to the next instant; true if it ends there.
  static bool fit(double& h, double remaining) {
    if (h >= remaining * (1.0 - 1e-12)) {
      h = remaining;
      return true;
    }
    if (h > 0.5 * remaining) h = 0.5 * remaining;
    return false;
  }

  // The step after an accepted step h (`wanted` before fitting it) of error `norm`.
  double accepted(double h, double wanted, double norm, int rejections) const {
    double factor = norm == 0.0 ? spec.max_factor
                                : std::min(spec.max_factor,
                                           std::max(spec.min_factor, spec.safety * std::pow(norm, exponent)));
    if (rejections) factor = std::min(factor, 1.0);
    // A step shortened to reach the instant says little about the step allowed.
    double h_next = h * factor;
    if (h < wanted && factor >= 1.0) h_next = std::max(h_next, wanted);
    return std::min(h_next, max_step);
  }

  // The step to try after rejecting h at error `norm` (not finite: the smallest ratio).
  double rejected(double h, double norm) const {
    return h * (std::isfinite(norm) ? std::max(spec.min_factor, spec.safety * std::pow(norm, exponent))
                                    : spec.min_factor);
  }
};

// The arm's record of a step the control accepted or rejected (integrators.ErrorControlledIntegrator).
inline void record_accepted(IntegrationStats& stats, double h) {
  ++stats.accepted;
  stats.smallest_step = std::min(stats.smallest_step, h);
  stats.largest_step = std::max(stats.largest_step, h);
}

// The arm's limits of the error control: the step fell below min_step, or too many rejections.
inline bool gives_up(const ErrorControlSpec& spec, double h, int rejections) {
  return h < spec.min_step || rejections >= spec.max_rejections;
}

// step_control.error_norm: the RMS of error_j / (atol_j + rtol max(|y_j|, |y_new_j|)) over the first
// m entries, summed in entry order, and the scaled errors in `ratio`. NaN for a non-finite step.
inline double error_norm(const Vector& error, const Vector& y, const Vector& y_new, const Vector& atol, double rtol,
                         Eigen::Index m, Vector& ratio) {
  double squares = 0.0;
  for (Eigen::Index j = 0; j < m; ++j) {
    const double scale = atol[j] + rtol * std::max(std::abs(y[j]), std::abs(y_new[j]));
    ratio[j] = error[j] / scale;
    squares += ratio[j] * ratio[j];
  }
  return std::sqrt(squares / m);
}

// The one RK4 (runge_kutta.rk4_state_step), on a first-order system: y in place.
struct RK4 {
  Vector k1, k2, k3, k4, stage;
  explicit RK4(Eigen::Index size) : k1(size), k2(size), k3(size), k4(size), stage(size) {}

  // One step of size h from y at t; k1 = rate(t, y) already filled when have_k1.
  void step(Rate rate, double t, Vector& y, double h, bool have_k1) {
    const double half = 0.5 * h;
    if (!have_k1) rate(t, y, k1);
    stage = y + half * k1;
    rate(t + half, stage, k2);
    stage = y + half * k2;
    rate(t + half, stage, k3);
    stage = y + h * k3;
    rate(t + h, stage, k4);
    y = y + (h / 6.0) * (k1 + 2.0 * (k2 + k3) + k4);
  }
};

// The arm's form of a first-order system, y = (q, v), y' = (v, accel(t, q, v)) (runge_kutta.joint_rate).
struct JointRate {
  Accel accel;
  int n;
  Vector& q;
  Vector& v;
  Vector& a;
  void operator()(double t, const Vector& y, Vector& ydot) const {
    q = y.head(n);
    v = y.tail(n);
    accel(t, q, v, a);
    ydot.head(n) = v;
    ydot.tail(n) = a;
  }
};

// RK4 steps of the arm: (q, v) in and out, through the one RK4 (runge_kutta.rk4_step).
struct JointRK4 {
  int n;
  RK4 rk4;
  Vector y, q, v, a;
  explicit JointRK4(int n) : n(n), rk4(2 * n), y(2 * n), q(n), v(n), a(n) {}

  // One step of size h from (q, v) at t into (q, v); a1 = accel(t, q, v) when given.
  void step(Accel accel, double t, Vector& q_io, Vector& v_io, double h, const Vector* a1_given) {
    y << q_io, v_io;
    if (a1_given) {
      rk4.k1.head(n) = v_io;
      rk4.k1.tail(n) = *a1_given;
    }
    JointRate rate{accel, n, q, v, a};
    rk4.step(rate, t, y, h, a1_given != nullptr);
    q_io = y.head(n);
    v_io = y.tail(n);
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
  JointRK4 rk4_;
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
  // -1 / (4 + 1): the step-size rule's exponent for the fourth-order error estimate.
  static constexpr double exponent = -0.2;
  static constexpr double e[7] = {-71.0 / 57600, 0.0, 71.0 / 16695, -71.0 / 1920,
                                  17253.0 / 339200, -22.0 / 525, 1.0 / 40};
  // The dense output's last coefficient (Hairer's DOPRI5; runge_kutta.DP45_D).
  static constexpr double d[7] = {-12715105075.0 / 11282082432, 0.0, 87487479700.0 / 32700410799,
                                  -10690763975.0 / 1880347072, 701980252875.0 / 199316789632,
                                  -1453857185.0 / 822651844, 69997945.0 / 29380423};
};

// The one Dormand-Prince stage set (runge_kutta.dp45_stages, dp45_error): the seven stages k of a
// step, its fifth-order solution and its error estimate, on a first-order system of `size` entries.
struct DP45Stages {
  std::array<Vector, 7> k;
  Vector stage, y_new, error;
  explicit DP45Stages(Eigen::Index size) : stage(size), y_new(size), error(size) {
    for (Vector& row : k) row.resize(size);
  }

  // runge_kutta.weighted: sum_j w_j k_j over `count` stages in stage order, zero weights skipped.
  template <int Count>
  void weighted(const double (&w)[Count], int count, Vector& out) const {
    for (Eigen::Index i = 0; i < out.size(); ++i) {
      double total = w[0] * k[0][i];
      for (int j = 1; j < count; ++j)
        if (w[j] != 0.0) total = total + w[j] * k[j][i];
      out[i] = total;
    }
  }

  // Stages 2-7 of a step of size h from y at t, k[0] = rate(t, y) filled: y_new and error.
  void step(Rate rate, double t, const Vector& y, double h) {
    using T = DP45Tableau;
    for (int s = 0; s < 6; ++s) {
      Vector& out = s < 5 ? stage : y_new;
      weighted(T::a[s], s + 1, out);
      out = y + h * out;
      rate(t + T::c[s + 1] * h, out, k[s + 1]);
    }
    weighted(T::e, 7, error);
    error = h * error;
  }

  // First same as last: the accepted step's last stage is the next step's first.
  void carry_last() { std::swap(k[0], k[6]); }

  // The dense output's coefficients (five rows) of the step of size h from y to y_new, before
  // carry_last, over the first `count` entries (runge_kutta.dp45_dense_output).
  void dense_output(const Vector& y, double h, Eigen::Index count, RowMatrix& dense) const {
    using T = DP45Tableau;
    for (Eigen::Index j = 0; j < count; ++j) {
      const double change = y_new[j] - y[j];
      const double start_slope = h * k[0][j] - change;
      double sum = 0.0;
      for (int s = 0; s < 7; ++s) sum += T::d[s] * k[s][j];
      dense(0, j) = y[j];
      dense(1, j) = change;
      dense(2, j) = start_slope;
      dense(3, j) = change - h * k[6][j] - start_slope;
      dense(4, j) = h * sum;
    }
  }

  // The state at the fraction theta of a step with dense output `dense`, first `count` entries
  // (runge_kutta.dp45_interpolate).
  static void interpolate(const RowMatrix& dense, double theta, Eigen::Index count, Vector& y) {
    const double rest = 1.0 - theta;
    for (Eigen::Index j = 0; j < count; ++j)
      y[j] = dense(0, j) +
             theta * (dense(1, j) + rest * (dense(2, j) + theta * (dense(3, j) + rest * dense(4, j))));
  }

  // The stages as the rows of one matrix (StepFailure.stages).
  RowMatrix rows() const {
    RowMatrix out(7, k[0].size());
    for (int s = 0; s < 7; ++s) out.row(s) = k[s].transpose();
    return out;
  }
};

class DormandPrince45 {
 public:
  DormandPrince45(const DormandPrinceSpec& spec, int n)
      : spec_(spec.control), n_(n), stages_(2 * n), dense_(5, 2 * n), y_(2 * n), ratio_(2 * n), q_(n), v_(n),
        a_(n), atol_(2 * n) {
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
    const int n = n_;
    Vector& k0 = stages_.k[0];
    if (restart || !started_) {
      y_ << q, v;
      k0.head(n) = v;
      k0.tail(n) = a;
      ++stats.restarts;
      started_ = true;
    } else {
      t = t_;
    }
    JointRate rate{accel, n, q_, v_, a_};
    double h = control_.first(h_, stop_at - t);
    int rejections = 0;
    while (t < t_end) {
      const double wanted = h;
      const bool last = StepControl::fit(h, stop_at - t);
      stages_.step(rate, t, y_, h);
      stats.evaluations += 6;
      const double norm = error_norm(stages_.error, y_, stages_.y_new, atol_, spec_.rtol, 2 * n, ratio_);
      if (norm <= 1.0) {  // NaN is rejected
        record_accepted(stats, h);
        const double h_next = control_.accepted(h, wanted, norm, rejections);
        const double t_new = last ? stop_at : t + h;
        if (t_new > t_end) {  // the step crosses the instant
          stages_.dense_output(y_, h, 2 * n, dense_);
          dense_start_ = t;
          dense_step_ = h;
        }
        t = t_new;
        y_ = stages_.y_new;
        stages_.carry_last();
        h = h_next;
        rejections = 0;
        continue;
      }
      ++rejections;
      const double tried = h;
      ++stats.rejected;
      h = control_.rejected(h, norm);
      if (gives_up(spec_, h, rejections)) {
        failure = StepFailure{t, tried, h, norm, rejections, y_, ratio_, stages_.rows()};
        return false;
      }
    }
    h_ = h;
    t_ = t;
    if (t > t_end) {
      DP45Stages::interpolate(dense_, (t_end - dense_start_) / dense_step_, 2 * n, stages_.stage);
      q = stages_.stage.head(n);
      v = stages_.stage.tail(n);
    } else {
      q = y_.head(n);
      v = y_.tail(n);
    }
    return true;
  }

 private:
  const ErrorControlSpec& spec_;
  StepControl control_{step_control_of(spec_), DP45Tableau::exponent, spec_.max_step};
  int n_;
  bool at_jumps_ = false, started_ = false;
  DP45Stages stages_;
  RowMatrix dense_;
  Vector y_, ratio_, q_, v_, a_, atol_;
  double h_ = 0.0, t_ = 0.0, dense_start_ = 0.0, dense_step_ = 0.0;
};

}  // namespace nnsmc
