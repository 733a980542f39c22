// The interface every kernel controller shares, twin of controllers/base.py: torque() never changes
// the controller, update() performs one adaptation step, log_gains() writes the adapted weights.
#pragma once

#include <cmath>
#include <limits>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "nnsmc/model/robot_model.hpp"
#include "nnsmc/controllers/sliding_surface.hpp"

namespace nnsmc {

class Controller {
 public:
  virtual ~Controller() = default;
  // Joint torque [N m] for the measured state (q, v) at time t [s].
  virtual void torque(double t, const Vector& q, const Vector& v, const ReferenceSample& ref,
                      Vector& tau) = 0;
  // One adaptation step, given the torque tau applied from t on.
  virtual void update(double t, const Vector& q, const Vector& v, const ReferenceSample& ref,
                      const Vector& tau) {}
  // Whether update() can change the torque law at a control instant (adapted weights, or a state
  // stepped once per period), so that the continuous-mode integrator restarts there. Each law
  // declares it, as its Python class's `torque_jumps`.
  virtual bool torque_jumps() const = 0;
  // Width of one logged row of adapted gains (0 for fixed-gain laws).
  virtual int gain_width() const { return 0; }
  virtual void log_gains(double* row) const {}
  // An adapting law also has `State final_state() const`, its adapted state after the run as a
  // named struct (controllers/registry.hpp collects them), for the Python object to take back, and
  // `void restore(const State&)`, its inverse (a warm start; std::invalid_argument on wrong sizes).
};


// A restored state's block (restore() of an adapting law): refused unless of shape (rows, cols)
// and finite, with std::invalid_argument naming the record's field.
// A restored state's entry outside the law's bounds (restore() of an adapting law): x(row, col) must
// be within [low, high] (open at a bound given as `open`: > low rather than >=); std::invalid_argument
// naming the field, the entry, its value and the bound.
inline void check_restored_within(const char* field, Eigen::Index row, Eigen::Index col, double x, double low,
                                  double high, bool open_low = false) {
  const bool below = open_low ? !(x > low) : !(x >= low);
  if (!below && x <= high) return;
  auto text = [](double value) { return std::to_string(value); };
  throw std::invalid_argument(std::string(field) + " is " + text(x) + " at (" + std::to_string(row) + ", " +
                              std::to_string(col) + "), outside the law's bounds " + (open_low ? "(" : "[") +
                              text(low) + ", " + text(high) + "]: restore a state of this law with these bounds");
}

template <class Block>
void check_restored(const char* field, const Block& x, Eigen::Index rows, Eigen::Index cols) {
  if (x.rows() != rows || x.cols() != cols)
    throw std::invalid_argument(std::string(field) + " has shape (" + std::to_string(x.rows()) + ", " +
                                std::to_string(x.cols()) + "), expected (" + std::to_string(rows) + ", " +
                                std::to_string(cols) + "): restore a state of this law on this model");
  if (!x.allFinite())
    throw std::invalid_argument(std::string(field) + " is not finite: restore a state saved before a fault");
}

// y = tanh(x) elementwise by std::tanh (Eigen's packet tanh may be an approximation), into a
// preallocated y: the C library's tanh, as controllers/base.py's libm_tanh (numpy's own differs by an ulp).
inline void tanh_into(const Vector& x, Vector& y) {
  for (Eigen::Index i = 0; i < x.size(); ++i) y[i] = std::tanh(x[i]);
}

}  // namespace nnsmc
