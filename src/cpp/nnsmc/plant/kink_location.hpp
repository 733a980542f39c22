// Where a step crosses a kink of its right-hand side (the zero of a switching function), and the
// steps that cross it instead: one to just before it and a short one across it. Twin of
// plant/kink_location.py; the hydraulic bench's error-controlled steps use it (hydraulic_stepping.cpp).
#pragma once

#include <array>

#include "nnsmc/plant/function_ref.hpp"
#include "nnsmc/plant/integrators.hpp"

namespace nnsmc {

// kink_location.KINK_RETRIES: the most times the steps are planned again around one kink.
constexpr int kKinkRetries = 4;

// kink_location.KINK_MOST: the most kinks located in one control period.
constexpr int kKinkMost = 32;

// kink_location.sliding: whether a kink at the fraction lo of a step, right after a step that crossed one, is
// one the state slides along (left to the error control).
inline bool sliding(double lo, bool after_crossing) { return after_crossing && lo == 0.0; }

// Whether any switching function of g has changed sign from g0 (g0_j g_j < 0).
inline bool crosses(const Vector& g0, const Vector& g) {
  for (Eigen::Index j = 0; j < g0.size(); ++j)
    if (g0[j] * g[j] < 0.0) return true;
  return false;
}

// kink_location.kink_bracket: where a step whose switching functions go from g0 to g1 crosses its
// first kink, [lo, hi] as fractions of the step, bisected to hi - lo <= window / 4; false when it
// crosses none. values_at(theta, g) fills g with the functions at the fraction theta of the step;
// `g` is the workspace.
inline bool kink_bracket(const Vector& g0, const Vector& g1, function_ref<void(double, Vector&)> values_at,
                         double window, Vector& g, double& lo, double& hi) {
  if (!crosses(g0, g1)) return false;
  lo = 0.0;
  hi = 1.0;
  while (hi - lo > 0.25 * window) {
    const double middle = 0.5 * (lo + hi);
    values_at(middle, g);
    if (crosses(g0, g))
      hi = middle;
    else
      lo = middle;
  }
  return true;
}

// kink_location.kink_plan: the steps that replace a step h over a kink at [lo, hi] of it, in order: to
// lo h, just before it (none when lo = 0), then window h / 2 across it.
struct KinkPlan {
  std::array<double, 2> length{};
  std::array<bool, 2> across{};
  int size = 0, next = 0;

  bool empty() const { return next >= size; }
  // The next planned step's length into h; whether it crosses the kink.
  bool pop(double& h) {
    h = length[next];
    return across[next++];
  }
  void clear() { size = next = 0; }
  void make(double h, double lo, double window) {
    size = next = 0;
    if (lo > 0.0) {
      length[size] = lo * h;
      across[size++] = false;
    }
    length[size] = 0.5 * window * h;
    across[size++] = true;
  }
};

// kink_location.planned_fit: a planned step h with `remaining` [s] left to the instant; true if it ends there.
inline bool planned_fit(double& h, double remaining) {
  if (h >= remaining * (1.0 - 1e-12)) {
    h = remaining;
    return true;
  }
  return false;
}

// Whether the accepted Dormand-Prince step of size h from y (its stages `dp45`), over which the
// switching functions go from g0 to g1, crosses a kink; then `plan` holds the steps that replace it.
// switches(x, g) fills g at a state x; the kink is bracketed on the step's dense output over the
// state's first m entries (hydraulics/stepping.py's _dense_values). A kink the state slides along
// (sliding, after_crossing: the step before crossed one) is not planned. dense, x and g are workspaces.
template <class Switches>
bool plan_kink(const DP45Stages& dp45, const Vector& y, double h, Eigen::Index m, const Vector& g0, const Vector& g1,
               double window, bool after_crossing, Switches& switches, RowMatrix& dense, Vector& x, Vector& g,
               KinkPlan& plan) {
  bool filled = false;
  auto values_at = [&](double theta, Vector& out) {
    if (!filled) dp45.dense_output(y, h, m, dense);
    filled = true;
    DP45Stages::interpolate(dense, theta, m, x);
    switches(x, out);
  };
  double lo = 0.0, hi = 1.0;
  if (!kink_bracket(g0, g1, values_at, window, g, lo, hi) || sliding(lo, after_crossing)) return false;
  plan.make(h, lo, window);
  return true;
}

}  // namespace nnsmc
