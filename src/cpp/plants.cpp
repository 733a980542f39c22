// The plants' translation unit: the rigid plant's dynamics (aba through the library, friction,
// payload), the torque sources and the hydraulic plant (plant/plant.hpp,
// plant/hydraulics/hydraulic_plant.hpp declare them).
#include <algorithm>
#include <cmath>
#include <limits>

#include "nnsmc/model/dynamics.hpp"
#include "nnsmc/plant/actuators.hpp"
#include "nnsmc/plant/hydraulics/chamber.hpp"
#include "nnsmc/plant/hydraulics/cylinder_actuator.hpp"
#include "nnsmc/plant/hydraulics/end_stop.hpp"
#include "nnsmc/plant/hydraulics/inner_loop.hpp"
#include "nnsmc/plant/hydraulics/kinks.hpp"
#include "nnsmc/plant/hydraulics/hydraulic_plant.hpp"
#include "nnsmc/plant/hydraulics/port_valves.hpp"
#include "nnsmc/plant/hydraulics/seal_friction.hpp"
#include "nnsmc/plant/hydraulics/sensor_noise.hpp"
#include "nnsmc/plant/hydraulics/servo_valve.hpp"
#include "nnsmc/plant/hydraulics/supply.hpp"
#include "nnsmc/plant/integrators.hpp"
#include "nnsmc/plant/plant.hpp"

namespace nnsmc {

Plant::Plant(const PlantSpec& spec)
    : spec_(spec), model_(spec.robot->model), dynamics_(*spec.robot, &model_), body_(model_.inertias[spec.attachment.joint]),
      tau_(spec.friction.viscous.size()) {
  has_friction_ = (spec.friction.viscous.array() != 0.0).any() || (spec.friction.coulomb.array() != 0.0).any();
  load_payload(spec.changes.masses.empty() ? 0.0 : spec.changes.masses[0]);
}

void Plant::load_payload(double mass) {
  mass_ = mass;
  const PayloadAttachment& at = spec_.attachment;
  model_.inertias[at.joint] = mass == 0.0 ? body_ : body_ + Inertia(mass, at.lever, Eigen::Matrix3d(mass * at.inertia_per_kg));
  dynamics_.body_changed(at.joint);
}

size_t Plant::load_payload_at_step(long k, size_t next) {
  const PayloadChanges& changes = spec_.changes;
  while (next < changes.steps.size() && k >= changes.steps[next]) load_payload(changes.masses[next++]);
  return next;
}

void Plant::accel(const Vector& q, const Vector& v, const Vector& tau, Vector& out, const Vector* held) {
  if (has_friction_) {
    for (Eigen::Index i = 0; i < tau.size(); ++i)  // JointFriction.torque
      tau_[i] = tau[i] - (spec_.friction.viscous[i] * v[i] + spec_.friction.coulomb[i] * (held ? (*held)[i] : sign(v[i])));
    out = dynamics_.forward(q, v, tau_);
  } else {
    out = dynamics_.forward(q, v, tau);
  }
}

TorqueSources::TorqueSources(Plant& plant, const ActuatorSpec& actuators, int n)
    : plant_(plant), actuators_(actuators), tau_(Vector::Zero(n)), rk4_(n) {}

const Vector& TorqueSources::hold(const Vector& tau_cmd, double dt) {
  if (actuators_.limited) apply_limits(actuators_, tau_cmd, dt, tau_); else tau_ = tau_cmd;
  return tau_;
}

bool TorqueSources::advance(double t, Vector& q, Vector& v, double dt, int substeps, StepFailure&) {
  const double h = dt / substeps;
  auto held = [&](double, const Vector& q_stage, const Vector& v_stage, Vector& a) {
    plant_.accel(q_stage, v_stage, tau_, a);
  };
  for (int i = 0; i < substeps; ++i) rk4_.step(held, t + i * h, q, v, h, nullptr);
  return true;
}

HydraulicPlant::HydraulicPlant(const HydraulicSpec& spec, Plant& arm, int n)
    : spec_(spec), arm_(arm), n_(n), m_(6 * n + 1), x_(6 * n + 1), ledger_(13 * n + 4), tau_ref_(n), q_(n), v_(n),
      a_(n), y_(n), jacobian_(n), stop_(n), torque_(n), command_(n), p_a_(n), p_b_(n), rate_a_(n), rate_b_(n),
      ledger_rate_(13 * n + 4), z_(19 * n + 5), rk4_(19 * n + 5), dp45_(19 * n + 5), ratio_(6 * n + 1),
      control_{spec.stepping.control, DP45Tableau::exponent}, g0_(kJointSwitches * n + kSupplySwitches),
      g1_(g0_.size()), g_(g0_.size()), x_stage_(6 * n + 1), dense_(5, 6 * n + 1), memory_(Vector::Zero(n)), loop_command_(Vector::Zero(n)),
      loop_integral_(Vector::Zero(n)) {}

void HydraulicPlant::start() {
  x_ = spec_.initial_state;
  ledger_.setZero();
  step_ = std::numeric_limits<double>::infinity();
  memory_.setZero();
  loop_command_.setZero();
  loop_integral_.setZero();
  sample_ = 0;
  safe_ = false;
}

const Vector& HydraulicPlant::hold(const Vector& tau_cmd, double) {
  safe_ = false;
  tau_ref_ = tau_cmd;
  if (spec_.inner_loop.rate > 0.0) {
    sample_loop(x_);
    terms(x_);
    return torque_;
  }
  terms(x_);
  for (int i = 0; i < n_; ++i) memory_[i] = valve_played(spec_.valve, command_[i], memory_[i]);
  return torque_;
}

const Vector& HydraulicPlant::hold_safe() {
  safe_ = true;
  memory_.setZero();
  loop_command_.setZero();
  terms(x_);
  return torque_;
}

void HydraulicPlant::pressures(Vector& p_a, Vector& p_b) {
  kinematics(x_);
  for (int i = 0; i < n_; ++i) {
    const ActuatorPoint point = point_of(x_, i);
    p_a[i] = point.p_a;
    p_b[i] = point.p_b;
  }
}

int HydraulicPlant::loop_samples(double dt) const {
  return spec_.inner_loop.rate > 0.0 ? static_cast<int>(std::lround(spec_.inner_loop.rate * dt)) : 1;
}

void HydraulicPlant::sample_loop(const Vector& z) {
  const InnerLoopSpec& loop = spec_.inner_loop;
  kinematics(z);
  const auto sensors = static_cast<std::uint64_t>(2 * n_);
  if (safe_) {  // the safe command holds: the loop's command and memory stay centred, its integral frozen
    ++sample_;
    return;
  }
  for (int i = 0; i < n_; ++i) {
    ActuatorPoint point = point_of(z, i);
    if (loop.pressure_noise > 0.0) {
      const auto seed = static_cast<std::uint64_t>(loop.noise_seed);
      const std::uint64_t first = static_cast<std::uint64_t>(sample_) * sensors;
      point.p_a = point.p_a + loop.pressure_noise * noise_normal(seed, first + i);
      point.p_b = point.p_b + loop.pressure_noise * noise_normal(seed, first + n_ + i);
    }
    loop_command_[i] = inner_loop_command(loop, spec_.fluid, spec_.valve, point, tau_ref_[i], loop_integral_[i]);
    if (loop.integral_time > 0.0)
      loop_integral_[i] = loop_integral_[i] + (1.0 / loop.rate / loop.integral_time) * force_error(point, tau_ref_[i]);
    memory_[i] = valve_played(spec_.valve, loop_command_[i], memory_[i]);
  }
  ++sample_;
}

void HydraulicPlant::record(HydraulicLog& log, long row) const {
  log.p_a.row(row) = p_a_.transpose();
  log.p_b.row(row) = p_b_.transpose();
  log.spool.row(row) = x_.segment(4 * n_, n_).transpose();
  log.valve_command.row(row) = command_.transpose();
  log.stop_torque.row(row) = (jacobian_.array() * stop_.array()).transpose();
  for (int i = 0; i < n_; ++i) log.valve_saturated(row, i) = std::abs(command_[i]) >= 1.0 ? 1.0 : 0.0;
  log.content_a.row(row) = x_.segment(2 * n_, n_).transpose();
  log.content_b.row(row) = x_.segment(3 * n_, n_).transpose();
  for (int b = 0; b < HydraulicLog::kLedgerBlocks; ++b) log.ledger(b)->row(row) = ledger_.segment(b * n_, n_).transpose();
  log.supply(row, 0) = x_[6 * n_];
  for (int j = 0; j < 4; ++j) log.supply(row, 1 + j) = ledger_[13 * n_ + j];
}

double HydraulicPlant::held_command(const ActuatorPoint& point, int i) const {
  if (safe_) return 0.0;
  if (spec_.inner_loop.rate > 0.0) return loop_command_[i];  // held between the loop's samples
  return inner_loop_command(spec_.inner_loop, spec_.fluid, spec_.valve, point, tau_ref_[i]);
}

void HydraulicPlant::kinematics(const Vector& x) {
  for (int i = 0; i < n_; ++i) {
    y_[i] = x[i];
    jacobian_[i] = 1.0;
  }
  for (int joint : spec_.arrays.cylinders) cylinder_kinematics(spec_.cylinder, x[joint], y_[joint], jacobian_[joint]);
}

ActuatorPoint HydraulicPlant::point_of(const Vector& x, int i) const {
  const ActuatorArrays& s = spec_.arrays;
  const double a_a = s.area_a[i], a_b = s.area_b[i], dead = s.dead_volume[i];
  ActuatorPoint point{a_a, a_b, s.leakage[i], jacobian_[i], jacobian_[i] * x[n_ + i], 0.0, 0.0, 0.0, 0.0};
  // floor at half the dead volume: only a run deep inside a stop gets there
  point.volume_a = std::max(dead + a_a * (y_[i] - s.travel_low[i]), 0.5 * dead);
  point.volume_b = std::max(dead + a_b * (s.travel_high[i] - y_[i]), 0.5 * dead);
  point.p_a = oil_pressure(spec_.fluid, point.volume_a / x[2 * n_ + i]);
  point.p_b = oil_pressure(spec_.fluid, point.volume_b / x[3 * n_ + i]);
  return point;
}

void HydraulicPlant::terms(const Vector& x) {
  const ActuatorArrays& s = spec_.arrays;
  const FluidSpec& fluid = spec_.fluid;
  const double ps = x[6 * n_], pt = fluid.tank_pressure;
  kinematics(x);
  const double h_s = oil_enthalpy(fluid, ps), h_t = oil_enthalpy(fluid, pt);
  double draws = 0.0;
  for (int i = 0; i < n_; ++i) {
    const double a_a = s.area_a[i], a_b = s.area_b[i], dead = s.dead_volume[i];
    const ActuatorPoint point = point_of(x, i);
    const double p_a = point.p_a, p_b = point.p_b;
    p_a_[i] = p_a;
    p_b_[i] = p_b;
    stop_[i] = end_stop_force(y_[i], point.ydot, s.stop_low[i], s.stop_high[i], s.stop_stiffness[i],
                              s.stop_damping[i]);
    const double seal = seal_friction_force(spec_.seal_friction, i, point.ydot, p_a, p_b);
    torque_[i] = jacobian_[i] * (a_a * p_a - a_b * p_b - seal + stop_[i]);  // eq. (5)
    command_[i] = held_command(point, i);
    double edges[4];
    valve_edges(spec_.valve, x[4 * n_ + i], p_a, p_b, ps, pt, edges);
    const double flow_a = edges[0] - edges[1], flow_b = edges[2] - edges[3];
    const double leakage = s.leakage[i] * (p_a - p_b);
    const double relief_a = relief_flow(spec_.ports, p_a), relief_b = relief_flow(spec_.ports, p_b);
    const double check_a = check_flow(spec_.ports, p_a, pt), check_b = check_flow(spec_.ports, p_b, pt);
    rate_a_[i] = flow_a - leakage - relief_a + check_a;
    rate_b_[i] = flow_b + leakage - relief_b + check_b;
    const double draw = edges[0] + edges[2];
    draws += draw;
    // the ledger (balances.py), block by block
    const double h_a = oil_enthalpy(fluid, p_a), h_b = oil_enthalpy(fluid, p_b);
    const double volume_rate_a = point.volume_a > 0.5 * dead ? a_a * point.ydot : 0.0;
    const double volume_rate_b = point.volume_b > 0.5 * dead ? -a_b * point.ydot : 0.0;
    const double valve_loss = edges[0] * (h_s - h_a) + edges[1] * (h_a - h_t) + edges[2] * (h_s - h_b) +
                              edges[3] * (h_b - h_t);
    const double entries[13] = {flow_a,
                                flow_b,
                                leakage,
                                relief_a,
                                relief_b,
                                check_a,
                                check_b,
                                draw,
                                valve_loss,
                                leakage * (h_a - h_b),
                                relief_a * (h_a - h_t) + relief_b * (h_b - h_t),
                                check_a * (h_t - h_a) + check_b * (h_t - h_b),
                                p_a * volume_rate_a + p_b * volume_rate_b};
    for (int b = 0; b < 13; ++b) ledger_rate_[b * n_ + i] = entries[b];
  }
  const SupplySpec& supply = spec_.supply;
  double pump, vented;
  if (supply.pump) {
    pump = supply.pump_flow;
    vented = supply_relief_flow(supply, ps);
    supply_rate_ = (pump - vented - draws) / supply_capacitance(supply, fluid, ps);
  } else {
    pump = draws;
    vented = 0.0;
    supply_rate_ = 0.0;
  }
  ledger_rate_[13 * n_] = pump;
  ledger_rate_[13 * n_ + 1] = vented;
  ledger_rate_[13 * n_ + 2] = pump * (h_s - h_t);
  ledger_rate_[13 * n_ + 3] = vented * (h_s - h_t);
}

void HydraulicPlant::rates(const Vector& z, Vector& zdot) {
  terms(z);
  q_ = z.head(n_);
  v_ = z.segment(n_, n_);
  arm_.accel(q_, v_, torque_, a_);
  zdot.head(n_) = v_;
  zdot.segment(n_, n_) = a_;
  zdot.segment(2 * n_, n_) = rate_a_;
  zdot.segment(3 * n_, n_) = rate_b_;
  zdot.segment(4 * n_, n_) = z.segment(5 * n_, n_);
  for (int i = 0; i < n_; ++i)
    zdot[5 * n_ + i] = spool_acceleration(spec_.valve, valve_played(spec_.valve, command_[i], memory_[i]),
                                          z[4 * n_ + i], z[5 * n_ + i]);
  zdot[6 * n_] = supply_rate_;
  zdot.tail(13 * n_ + 4) = ledger_rate_;
}


}  // namespace nnsmc
