// The plant's half of the simulator's sampled loop (SampledPlant), which the simulator's sampled
// mode (simulator.hpp) and the plant server (realtime/plant_server.hpp) both step a plant through,
// and the log a run fills. Twin of the plant's lines of simulation/python_engine.py's sampled loop.
#pragma once

#include <cmath>
#include <type_traits>
#include <variant>

#include "nnsmc/plant/hydraulics/hydraulic_plant.hpp"
#include "nnsmc/plant/measurement.hpp"
#include "nnsmc/plant/plant.hpp"
#include "nnsmc/simulation/simulator_spec.hpp"

namespace nnsmc {

// Within the limits, and finite (NaN fails every comparison).
inline bool within(const Vector& x, double bound) {
  for (Eigen::Index i = 0; i < x.size(); ++i)
    if (!(std::abs(x[i]) <= bound)) return false;
  return true;
}

// The plant's half of the sampled loop, in its one order: at period k measure (the controller then
// computes its command), hold the command, record the row, (the controller adapts), load the payload
// due at k, advance dt. The simulator's sampled mode and the plant server (realtime/plant_server.hpp)
// both step a plant through it, so a controller in another process reproduces a sampled run exactly.
// `Drive` is TorqueSources or HydraulicPlant; q and v are the true state, owned by the caller.
template <class Drive>
class SampledPlant {
 public:
  SampledPlant(const RunSpec& spec, Plant& plant, Drive& drive, int substeps, Vector& q, Vector& v)
      : spec_(spec), plant_(plant), drive_(drive), substeps_(substeps), q_(q), v_(v),
        sensor_(spec.measurement ? *spec.measurement : exact(), spec.dt, static_cast<int>(q.size())),
        q_read_(q.size()), v_read_(q.size()), tau_(Vector::Zero(q.size())) {}

  // Before period 0: the first payload, the drive started.
  void start() {
    change_ = plant_.load_payload_at_step(0, 0);
    drive_.start();
  }

  // Period k's measurement: what the controller reads (the true state without a measurement model).
  void measure(long k) {
    if (spec_.measurement) {
      sensor_.measure(k, q_, q_read_, v_read_);
    } else {
      q_read_ = q_;
      v_read_ = v_;
    }
  }
  const Vector& q_read() const { return q_read_; }
  const Vector& v_read() const { return v_read_; }

  // The command held over the period; the torque delivered [N m].
  const Vector& hold(const Vector& tau_cmd) {
    tau_ = drive_.hold(tau_cmd, spec_.dt);
    return tau_;
  }
  // The safe command held instead (a hydraulic plant's spools centred; torque sources apply
  // `tau_safe`, the safe torque the caller chose).
  const Vector& hold_safe(const Vector& tau_safe) {
    if constexpr (std::is_same_v<Drive, HydraulicPlant>) {
      tau_ = drive_.hold_safe();
    } else {
      tau_ = drive_.hold(tau_safe, spec_.dt);
    }
    return tau_;
  }
  const Vector& tau() const { return tau_; }

  // Log row k / every of a logged period (the plant's columns: the controller writes its gains);
  // false if it left the limits (the run then stops: Python's check reports the first such row).
  bool record(RunOutput& out, long k, const Vector& tau_cmd) {
    const long row = k / spec_.every;
    drive_.record(out.hydraulics, row);
    out.q.row(row) = q_.transpose();
    out.v.row(row) = v_.transpose();
    out.tau.row(row) = tau_.transpose();
    out.tau_cmd.row(row) = tau_cmd.transpose();
    if (spec_.measurement) {
      out.q_read.row(row) = q_read_.transpose();
      out.v_read.row(row) = v_read_.transpose();
    }
    out.rows = row + 1;
    if (within(q_, spec_.position_limit) && within(v_, spec_.velocity_limit) && within(tau_cmd, spec_.torque_limit))
      return true;
    out.status = RunOutput::LEFT_LIMITS;
    return false;
  }

  // The payload due at k, then dt under the held command; false (STEP_FAILED, `out.failure` filled)
  // where the drive's step fails.
  bool advance(RunOutput& out, long k) {
    change_ = plant_.load_payload_at_step(k, change_);
    if (drive_.advance(static_cast<double>(k) * spec_.dt, q_, v_, spec_.dt, substeps_, out.failure)) return true;
    out.status = RunOutput::STEP_FAILED;
    return false;
  }

 private:
  static const MeasurementSpec& exact() {
    static const MeasurementSpec none;
    return none;
  }

  const RunSpec& spec_;
  Plant& plant_;
  Drive& drive_;
  int substeps_;
  Vector& q_;
  Vector& v_;
  Sensor sensor_;
  Vector q_read_, v_read_, tau_;
  size_t change_ = 0;
};

// The log of a run of `rows` rows, every array sized (gains: `gain_width` columns).
inline RunOutput sized_output(const RunSpec& spec, long rows, int gain_width) {
  RunOutput out;
  const auto n = static_cast<Eigen::Index>(spec.q0.size());
  out.q.resize(rows, n);
  out.v.resize(rows, n);
  out.tau.resize(rows, n);
  out.tau_cmd.resize(rows, n);
  out.gains.resize(rows, gain_width);
  if (spec.measurement) {
    out.q_read.resize(rows, n);
    out.v_read.resize(rows, n);
  }
  if (std::holds_alternative<HydraulicDrive>(spec.drive)) out.hydraulics.resize(rows, static_cast<int>(n));
  return out;
}

}  // namespace nnsmc
