// Joint references q_d(t) and their first two derivatives, twin of trajectory/: the sinusoid of
// eq. (44)-(45) (SinusoidalReference) and the piecewise polynomial of SplineReference.
#pragma once

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "nnsmc/trajectory/trajectory_spec.hpp"

namespace nnsmc {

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

// numpy's clip(searchsorted(breaks, t, "right") - 1, 0, k - 1): the last break <= t, and the end
// pieces beyond the breaks.
inline Eigen::Index piece_at(const Vector& breaks, double t) {
  const double* first = breaks.data();
  const Eigen::Index i = std::upper_bound(first, first + breaks.size(), t) - first - 1;
  return std::min<Eigen::Index>(std::max<Eigen::Index>(i, 0), breaks.size() - 2);
}

// Horner's rule on `count` coefficients from row `row` of joint `joint`, in Python's order:
// p = c_0, then p = p s + c_j (built with -ffp-contract=off, so no fused multiply-add). Python
// pads the derivatives with leading zeros, and 0 s + c = c, so the results are the same floats.
inline double horner(const RowMatrix& c, Eigen::Index row, int count, Eigen::Index joint, double s) {
  double p = c(row, joint);
  for (int j = 1; j < count; ++j) p = p * s + c(row + j, joint);
  return p;
}

inline void sample_piecewise_polynomial(const PiecewisePolynomialSpec& r, double t, ReferenceSample& out) {
  const Eigen::Index i = piece_at(r.breaks, t);
  const double s = t - r.breaks[i];
  const int d = r.degree;
  for (Eigen::Index joint = 0; joint < r.coefficients.cols(); ++joint) {
    out.q[joint] = horner(r.coefficients, i * (d + 1), d + 1, joint, s);
    out.v[joint] = horner(r.velocity, i * d, d, joint, s);
    out.a[joint] = horner(r.acceleration, i * (d - 1), d - 1, joint, s);
  }
}

inline Eigen::Index reference_dof(const SinusoidSpec& r) { return r.offset.size(); }
inline Eigen::Index reference_dof(const PiecewisePolynomialSpec& r) { return r.coefficients.cols(); }

inline void sample_reference(const SinusoidSpec& r, double t, ReferenceSample& out) { sample_sinusoid(r, t, out); }
inline void sample_reference(const PiecewisePolynomialSpec& r, double t, ReferenceSample& out) {
  sample_piecewise_polynomial(r, t, out);
}

// Sizes and order checked once per run, so that sampling needs no checks.
inline void check_reference(const SinusoidSpec& s, Eigen::Index n) {
  for (const Vector* v : {&s.offset, &s.amplitude, &s.omega, &s.phase, &s.speed, &s.curvature})
    if (v->size() != n) throw std::invalid_argument("sinusoid reference: one constant per joint is needed");
}

inline void check_reference(const PiecewisePolynomialSpec& p, Eigen::Index n) {
  const Eigen::Index k = p.pieces(), d = p.degree;
  if (k < 1 || d < 2)
    throw std::invalid_argument("piecewise polynomial reference: at least one piece of degree >= 2 is needed");
  for (Eigen::Index i = 0; i < k; ++i)
    if (!(p.breaks[i] < p.breaks[i + 1]))
      throw std::invalid_argument("piecewise polynomial reference: breaks must increase strictly");
  if (p.coefficients.rows() != k * (d + 1) || p.velocity.rows() != k * d || p.acceleration.rows() != k * (d - 1) ||
      p.coefficients.cols() != n || p.velocity.cols() != n || p.acceleration.cols() != n)
    throw std::invalid_argument(
        "piecewise polynomial reference: coefficients must have (pieces (degree + 1 - derivative), nv) entries");
}

}  // namespace nnsmc
