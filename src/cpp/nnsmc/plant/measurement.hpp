// What the controller sees: encoder quantization, backward-difference velocity, optional first-order
// filter, additive noise. Twin of plant/measurement.py.
#pragma once

#include <cmath>

#include "nnsmc/plant/measurement_spec.hpp"

namespace nnsmc {

class Sensor {
 public:
  Sensor(const MeasurementSpec& spec, double dt, int n)
      : spec_(spec), dt_(dt), q_previous_(n), filtered_(Vector::Zero(n)), difference_(n) {}

  // Measured position [rad] and velocity [rad/s] at sample k for the true position q.
  void measure(long k, const Vector& q, Vector& q_measured, Vector& v_measured) {
    const double step = spec_.resolution;
    if (step == 0.0) {
      q_measured = q;
    } else {
      for (Eigen::Index i = 0; i < q.size(); ++i) q_measured[i] = step * std::nearbyint(q[i] / step);
    }
    if (spec_.position_noise.size()) q_measured += spec_.position_noise.row(k).transpose();
    if (first_) {
      difference_.setZero();
      first_ = false;
    } else {
      difference_ = (q_measured - q_previous_) / dt_;
    }
    q_previous_ = q_measured;
    filtered_ = filtered_ + spec_.beta * (difference_ - filtered_);
    v_measured = filtered_;
    if (spec_.velocity_noise.size()) v_measured += spec_.velocity_noise.row(k).transpose();
  }

 private:
  const MeasurementSpec& spec_;
  double dt_;
  Vector q_previous_, filtered_, difference_;
  bool first_ = true;
};

}  // namespace nnsmc
