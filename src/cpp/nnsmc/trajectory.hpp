// Eq. (44)-(45): q_d(t) = offset + amplitude sin(omega t + phase), twin of trajectory.py.
#pragma once

#include <cmath>

#include "model.hpp"

namespace nnsmc {

// The sinusoid's constants as SinusoidalReference.sampler() binds them: speed = amplitude omega,
// curvature = -amplitude omega^2, all computed on the Python side so both engines use the same
// floats.
struct SinusoidSpec {
  Vector offset, amplitude, omega, phase, speed, curvature;
};

inline void sample_sinusoid(const SinusoidSpec& r, double t, ReferenceSample& out) {
  const Eigen::Index n = r.offset.size();
  for (Eigen::Index i = 0; i < n; ++i) {
    const double angle = r.omega[i] * t + r.phase[i];
    const double sin = std::sin(angle);
    out.q[i] = r.offset[i] + r.amplitude[i] * sin;
    out.v[i] = r.speed[i] * std::cos(angle);
    out.a[i] = r.curvature[i] * sin;
  }
}

}  // namespace nnsmc
