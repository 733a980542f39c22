// The hydraulic plant's integration over a control period: fixed RK4 substeps, or error-controlled
// Dormand-Prince steps that locate the bench's kinks (twin of plant/hydraulics/stepping.py), and its
// switching functions (twin of plant/hydraulics/kinks.py). The rest of the plant is in plants.cpp.
#include <utility>

#include "nnsmc/plant/hydraulics/hydraulic_plant.hpp"
#include "nnsmc/plant/hydraulics/inner_loop.hpp"
#include "nnsmc/plant/hydraulics/kinks.hpp"
#include "nnsmc/plant/integrators.hpp"
#include "nnsmc/plant/kink_location.hpp"

namespace nnsmc {

bool HydraulicPlant::advance(double t, Vector& q, Vector& v, double dt, int substeps, StepFailure& failure) {
  z_.head(m_) = x_;
  z_.tail(13 * n_ + 4) = ledger_;
  z_.head(n_) = q;
  z_.segment(n_, n_) = v;
  const int samples = loop_samples(dt);
  const double interval = dt / samples;
  auto held = [this](double, const Vector& z, Vector& zdot) { rates(z, zdot); };  // the command is held
  int steps = 0, located = 0;  // over the whole period, its loop samples included
  for (int sample = 0; sample < samples; ++sample) {
    if (sample > 0) sample_loop(z_);  // the first sample was the hold's
    if (spec_.stepping.substeps > 0) {
      const double h = interval / substeps;
      for (int s = 0; s < substeps; ++s) rk4_.step(held, t + s * h, z_, h, false);
    } else if (!error_controlled(held, t + sample * interval, interval, steps, located, failure)) {
      return false;
    }
  }
  x_ = z_.head(m_);
  ledger_ = z_.tail(13 * n_ + 4);
  q = x_.head(n_);
  v = x_.segment(n_, n_);
  return true;
}

bool HydraulicPlant::error_controlled(Rate rate, double t0, double dt, int& steps, int& located,
                                      StepFailure& failure) {
  const StepSpec& stepping = spec_.stepping;
  const double window = stepping.kink_window;
  const bool locate = window < 1.0;  // 1: the error control alone
  double t = 0.0, h = control_.first(step_, dt), wanted = h;
  rate(t0, z_, dp45_.k[0]);
  if (locate) switches(z_, g0_);
  KinkPlan plan;
  int rejections = 0, retries = 0;
  bool after_crossing = false;
  while (t < dt) {
    bool crossing = false, last;
    if (!plan.empty()) {
      crossing = plan.pop(h);
      last = planned_fit(h, dt - t);
    } else {
      wanted = h;
      last = StepControl::fit(h, dt - t);
    }
    dp45_.step(rate, t0 + t, z_, h);
    const double norm = error_norm(dp45_.error, z_, dp45_.y_new, stepping.atol, stepping.rtol, m_, ratio_);
    if (++steps > stepping.max_steps) {
      failure = StepFailure{t0 + t, t0 + t + h, h, norm, rejections, x_, Vector(), RowMatrix()};
      return false;
    }
    if (norm <= 1.0) {  // NaN is rejected
      if (locate) {
        switches(dp45_.y_new, g1_);
        auto at = [this](const Vector& x, Vector& g) { switches(x, g); };
        if (!crossing && retries < kKinkRetries && located < kKinkMost &&
            plan_kink(dp45_, z_, h, m_, g0_, g1_, window, after_crossing, at, dense_, x_stage_, g_, plan)) {
          ++retries;
          ++located;
          continue;
        }
      }
      after_crossing = crossing;
      step_ = control_.accepted(h, wanted, norm, rejections);
      t = last ? dt : t + h;
      z_ = dp45_.y_new;
      if (locate) std::swap(g0_, g1_);
      dp45_.carry_last();
      h = step_;
      rejections = 0;
      if (plan.empty()) retries = 0;
    } else {
      plan.clear();
      h = control_.rejected(h, norm);
      ++rejections;
    }
  }
  return true;
}

void HydraulicPlant::switches(const Vector& x, Vector& g) {
  const Vector& coulomb = arm_.friction().coulomb;
  kinematics(x);
  for (int i = 0; i < n_; ++i) {
    const ActuatorPoint point = point_of(x, i);
    const double target = valve_played(spec_.valve, held_command(point, i), memory_[i]);
    double branches[3] = {1.0, 1.0, 1.0};
    if (!safe_ && spec_.inner_loop.rate <= 0.0)  // the command not held (held_command)
      inner_loop_branches(spec_.inner_loop, spec_.fluid, point, tau_ref_[i], branches);
    actuator_switches(spec_, point, x, i, n_, target, y_[i], coulomb[i], branches, g);
  }
  supply_switches(spec_.supply, x[6 * n_], n_, g);
}

}  // namespace nnsmc
