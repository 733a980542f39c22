// The binding layer of the kernel: nanobind classes for the run specification and its output, and
// the entry points. No physics here (see the headers in nnsmc/).
#include <chrono>
#include <string>
#include <tuple>
#include <vector>

#include <nanobind/eigen/dense.h>
#include <nanobind/nanobind.h>
#include <nanobind/stl/shared_ptr.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/tuple.h>
#include <nanobind/stl/vector.h>

#include <pinocchio/algorithm/aba.hpp>
#include <pinocchio/algorithm/rnea.hpp>

#include "nnsmc/simulator.hpp"

namespace nb = nanobind;
using namespace nb::literals;
using namespace nnsmc;

namespace {

// The bare Pinocchio work of one closed-loop evaluation, two rnea and one aba, `evaluations` times.
void pinocchio_floor(const RobotModel& plant, const RobotModel& nominal, const Vector& q,
                     const Vector& v, const Vector& tau, long evaluations) {
  nb::gil_scoped_release release;
  Data plant_data(plant.model), data(nominal.model), data_no_gravity(nominal.model_no_gravity);
  Vector a(q.size());
  for (long i = 0; i < evaluations; ++i) {
    a = pinocchio::rnea(nominal.model, data, q, v, tau);
    a -= pinocchio::rnea(nominal.model_no_gravity, data_no_gravity, q, v, tau);
    a = pinocchio::aba(plant.model, plant_data, q, v, a);
  }
}

}  // namespace

NB_MODULE(_core, m) {
  m.doc() = "The compiled run kernel of nnsmc-pin (see nnsmc_pin.simulation.native).";
  m.def("pinocchio_version", []() { return std::string(PINOCCHIO_VERSION); });

  nb::class_<RobotModel>(m, "Model")
      .def(nb::init<const std::string&>(), "serialized"_a)
      .def_prop_ro("nv", &RobotModel::nv);

  nb::class_<ActuatorSpec>(m, "ActuatorSpec")
      .def(nb::init<>())
      .def_rw("torque", &ActuatorSpec::torque)
      .def_rw("rate", &ActuatorSpec::rate)
      .def_rw("limited", &ActuatorSpec::limited);

  nb::class_<PlantSpec>(m, "PlantSpec")
      .def(nb::init<>())
      .def_rw("robot", &PlantSpec::robot)
      .def_rw("payload_joint", &PlantSpec::payload_joint)
      .def_rw("lever", &PlantSpec::lever)
      .def_rw("inertia_per_kg", &PlantSpec::inertia_per_kg)
      .def_rw("change_steps", &PlantSpec::change_steps)
      .def_rw("change_masses", &PlantSpec::change_masses)
      .def_rw("viscous", &PlantSpec::viscous)
      .def_rw("coulomb", &PlantSpec::coulomb)
      .def_rw("actuators", &PlantSpec::actuators);

  nb::class_<FluidSpec>(m, "FluidSpec")
      .def(nb::init<>())
      .def_rw("supply_pressure", &FluidSpec::supply_pressure)
      .def_rw("tank_pressure", &FluidSpec::tank_pressure)
      .def_rw("bulk_modulus", &FluidSpec::bulk_modulus);

  nb::class_<ValveSpec>(m, "ValveSpec")
      .def(nb::init<>())
      .def_rw("omega", &ValveSpec::omega)
      .def_rw("damping", &ValveSpec::damping)
      .def_rw("overlap", &ValveSpec::overlap)
      .def_rw("transition_pressure", &ValveSpec::transition_pressure)
      .def_rw("flow_coefficient", &ValveSpec::flow_coefficient);

  nb::class_<InnerLoopSpec>(m, "InnerLoopSpec")
      .def(nb::init<>())
      .def_rw("direct", &InnerLoopSpec::direct)
      .def_rw("force_bandwidth", &InnerLoopSpec::force_bandwidth);

  nb::class_<CylinderSpec>(m, "CylinderSpec")
      .def(nb::init<>())
      .def_rw("d0", &CylinderSpec::d0)
      .def_rw("d1", &CylinderSpec::d1)
      .def_rw("d2", &CylinderSpec::d2)
      .def_rw("q3_max", &CylinderSpec::q3_max);

  nb::class_<HydraulicSpec>(m, "HydraulicSpec")
      .def(nb::init<>())
      .def_rw("enabled", &HydraulicSpec::enabled)
      .def_rw("fluid", &HydraulicSpec::fluid)
      .def_rw("valve", &HydraulicSpec::valve)
      .def_rw("inner_loop", &HydraulicSpec::inner_loop)
      .def_rw("cylinder", &HydraulicSpec::cylinder)
      .def_rw("cylinders", &HydraulicSpec::cylinders)
      .def_rw("area_a", &HydraulicSpec::area_a)
      .def_rw("area_b", &HydraulicSpec::area_b)
      .def_rw("dead_volume", &HydraulicSpec::dead_volume)
      .def_rw("leakage", &HydraulicSpec::leakage)
      .def_rw("travel_low", &HydraulicSpec::travel_low)
      .def_rw("travel_high", &HydraulicSpec::travel_high)
      .def_rw("stop_low", &HydraulicSpec::stop_low)
      .def_rw("stop_high", &HydraulicSpec::stop_high)
      .def_rw("stop_stiffness", &HydraulicSpec::stop_stiffness)
      .def_rw("stop_damping", &HydraulicSpec::stop_damping)
      .def_rw("initial_state", &HydraulicSpec::initial_state);

  nb::class_<HydraulicLog>(m, "HydraulicLog")
      .def_ro("p_a", &HydraulicLog::p_a)
      .def_ro("p_b", &HydraulicLog::p_b)
      .def_ro("spool", &HydraulicLog::spool)
      .def_ro("valve_command", &HydraulicLog::valve_command)
      .def_ro("stop_torque", &HydraulicLog::stop_torque)
      .def_ro("valve_saturated", &HydraulicLog::valve_saturated);

  nb::class_<SinusoidSpec>(m, "SinusoidSpec")
      .def(nb::init<>())
      .def_rw("offset", &SinusoidSpec::offset)
      .def_rw("amplitude", &SinusoidSpec::amplitude)
      .def_rw("omega", &SinusoidSpec::omega)
      .def_rw("phase", &SinusoidSpec::phase)
      .def_rw("speed", &SinusoidSpec::speed)
      .def_rw("curvature", &SinusoidSpec::curvature);

  nb::class_<PiecewisePolynomialSpec>(m, "PiecewisePolynomialSpec")
      .def(nb::init<>())
      .def_rw("breaks", &PiecewisePolynomialSpec::breaks)
      .def_rw("coefficients", &PiecewisePolynomialSpec::coefficients)
      .def_rw("velocity", &PiecewisePolynomialSpec::velocity)
      .def_rw("acceleration", &PiecewisePolynomialSpec::acceleration)
      .def_rw("degree", &PiecewisePolynomialSpec::degree);

  nb::class_<ReferenceSpec>(m, "ReferenceSpec")
      .def(nb::init<>())
      .def_rw("kind", &ReferenceSpec::kind)
      .def_rw("sinusoid", &ReferenceSpec::sinusoid)
      .def_rw("piecewise_polynomial", &ReferenceSpec::piecewise_polynomial);
  m.attr("SINUSOID") = static_cast<int>(ReferenceSpec::SINUSOID);
  m.attr("PIECEWISE_POLYNOMIAL") = static_cast<int>(ReferenceSpec::PIECEWISE_POLYNOMIAL);

  nb::class_<PDSpec>(m, "PDSpec")
      .def(nb::init<>())
      .def_rw("kp", &PDSpec::kp)
      .def_rw("kd", &PDSpec::kd)
      .def_rw("gravity", &PDSpec::gravity);

  nb::class_<SMCSpec>(m, "SMCSpec")
      .def(nb::init<>())
      .def_rw("slope", &SMCSpec::slope)
      .def_rw("robust_gain", &SMCSpec::robust_gain)
      .def_rw("switching_gain", &SMCSpec::switching_gain);

  nb::class_<AdaptationSpec>(m, "AdaptationSpec")
      .def(nb::init<>())
      .def_rw("normalized", &AdaptationSpec::normalized)
      .def_rw("lower", &AdaptationSpec::lower)
      .def_rw("upper", &AdaptationSpec::upper)
      .def_rw("full_gradient", &AdaptationSpec::full_gradient)
      .def_rw("learning_rates", &AdaptationSpec::learning_rates)
      .def_rw("gain_threshold", &AdaptationSpec::gain_threshold)
      .def_rw("slope_threshold", &AdaptationSpec::slope_threshold)
      .def_rw("gain_dead_zone", &AdaptationSpec::gain_dead_zone)
      .def_rw("slope_dead_zone", &AdaptationSpec::slope_dead_zone)
      .def_rw("beta", &AdaptationSpec::beta)
      .def_rw("epsilon", &AdaptationSpec::epsilon)
      .def_rw("max_step", &AdaptationSpec::max_step)
      .def_rw("mean_square", &AdaptationSpec::mean_square);

  nb::class_<SensitivitySpec>(m, "SensitivitySpec")
      .def(nb::init<>())
      .def_rw("finite_difference", &SensitivitySpec::finite_difference)
      .def_rw("scale", &SensitivitySpec::scale)
      .def_rw("regularization_squared", &SensitivitySpec::regularization_squared)
      .def_rw("regularization", &SensitivitySpec::regularization)
      .def_rw("bound", &SensitivitySpec::bound)
      .def_rw("smoothing", &SensitivitySpec::smoothing)
      .def_rw("sign_only", &SensitivitySpec::sign_only)
      .def_rw("estimate", &SensitivitySpec::estimate)
      .def_rw("q_previous", &SensitivitySpec::q_previous)
      .def_rw("tau_previous", &SensitivitySpec::tau_previous)
      .def_rw("tau_before", &SensitivitySpec::tau_before)
      .def_rw("observed", &SensitivitySpec::observed);

  nb::class_<NNSMCSpec>(m, "NNSMCSpec")
      .def(nb::init<>())
      .def_rw("weights", &NNSMCSpec::weights)
      .def_rw("offset_input", &NNSMCSpec::offset_input)
      .def_rw("adaptation", &NNSMCSpec::adaptation)
      .def_rw("sensitivity", &NNSMCSpec::sensitivity);

  nb::class_<AdaptiveSMCSpec>(m, "AdaptiveSMCSpec")
      .def(nb::init<>())
      .def_rw("slope", &AdaptiveSMCSpec::slope)
      .def_rw("robust_gain", &AdaptiveSMCSpec::robust_gain)
      .def_rw("switching_gain", &AdaptiveSMCSpec::switching_gain)
      .def_rw("adaptation_rate", &AdaptiveSMCSpec::adaptation_rate)
      .def_rw("dead_zone", &AdaptiveSMCSpec::dead_zone)
      .def_rw("boundary_layer", &AdaptiveSMCSpec::boundary_layer)
      .def_rw("min_switching_gain", &AdaptiveSMCSpec::min_switching_gain)
      .def_rw("max_switching_gain", &AdaptiveSMCSpec::max_switching_gain)
      .def_rw("decrease", &AdaptiveSMCSpec::decrease)
      .def_rw("dt", &AdaptiveSMCSpec::dt);

  nb::class_<SlotineLiSpec>(m, "SlotineLiSpec")
      .def(nb::init<>())
      .def_rw("slope", &SlotineLiSpec::slope)
      .def_rw("damping", &SlotineLiSpec::damping)
      .def_rw("adaptation_gain", &SlotineLiSpec::adaptation_gain)
      .def_rw("parameters", &SlotineLiSpec::parameters)
      .def_rw("min_mass", &SlotineLiSpec::min_mass)
      .def_rw("min_eigenvalue", &SlotineLiSpec::min_eigenvalue)
      .def_rw("dt", &SlotineLiSpec::dt)
      .def_rw("log_masses", &SlotineLiSpec::log_masses);

  nb::class_<ControllerSpec>(m, "ControllerSpec")
      .def(nb::init<>())
      .def_rw("kind", &ControllerSpec::kind)
      .def_rw("nominal", &ControllerSpec::nominal)
      .def_rw("pd", &ControllerSpec::pd)
      .def_rw("smc", &ControllerSpec::smc)
      .def_rw("nnsmc", &ControllerSpec::nnsmc)
      .def_rw("asmc", &ControllerSpec::asmc)
      .def_rw("slotine_li", &ControllerSpec::slotine_li);
  m.attr("PD") = static_cast<int>(ControllerSpec::PD_LAW);
  m.attr("SMC") = static_cast<int>(ControllerSpec::SMC_LAW);
  m.attr("NNSMC") = static_cast<int>(ControllerSpec::NNSMC_LAW);
  m.attr("ASMC") = static_cast<int>(ControllerSpec::ASMC_LAW);
  m.attr("SLOTINE_LI") = static_cast<int>(ControllerSpec::SLOTINE_LI_LAW);

  nb::class_<IntegratorSpec>(m, "IntegratorSpec")
      .def(nb::init<>())
      .def_rw("method", &IntegratorSpec::method)
      .def_rw("step", &IntegratorSpec::step)
      .def_rw("rtol", &IntegratorSpec::rtol)
      .def_rw("atol_q", &IntegratorSpec::atol_q)
      .def_rw("atol_v", &IntegratorSpec::atol_v)
      .def_rw("first_step", &IntegratorSpec::first_step)
      .def_rw("min_step", &IntegratorSpec::min_step)
      .def_rw("max_step", &IntegratorSpec::max_step)
      .def_rw("safety", &IntegratorSpec::safety)
      .def_rw("min_factor", &IntegratorSpec::min_factor)
      .def_rw("max_factor", &IntegratorSpec::max_factor)
      .def_rw("max_rejections", &IntegratorSpec::max_rejections)
      .def_rw("jacobian_every", &IntegratorSpec::jacobian_every);
  m.attr("DP45") = static_cast<int>(IntegratorSpec::DP45);
  m.attr("RK4") = static_cast<int>(IntegratorSpec::RK4);
  m.attr("ROS2") = static_cast<int>(IntegratorSpec::ROS2);

  nb::class_<MeasurementSpec>(m, "MeasurementSpec")
      .def(nb::init<>())
      .def_rw("enabled", &MeasurementSpec::enabled)
      .def_rw("resolution", &MeasurementSpec::resolution)
      .def_rw("beta", &MeasurementSpec::beta)
      .def_rw("position_noise", &MeasurementSpec::position_noise)
      .def_rw("velocity_noise", &MeasurementSpec::velocity_noise);

  nb::class_<RunSpec>(m, "RunSpec")
      .def(nb::init<>())
      .def_rw("plant", &RunSpec::plant)
      .def_rw("hydraulics", &RunSpec::hydraulics)
      .def_rw("controller", &RunSpec::controller)
      .def_rw("reference", &RunSpec::reference)
      .def_rw("q0", &RunSpec::q0)
      .def_rw("v0", &RunSpec::v0)
      .def_rw("sampled", &RunSpec::sampled)
      .def_rw("dt", &RunSpec::dt)
      .def_rw("steps", &RunSpec::steps)
      .def_rw("every", &RunSpec::every)
      .def_rw("substeps", &RunSpec::substeps)
      .def_rw("integrator", &RunSpec::integrator)
      .def_rw("measurement", &RunSpec::measurement)
      .def_rw("position_limit", &RunSpec::position_limit)
      .def_rw("velocity_limit", &RunSpec::velocity_limit)
      .def_rw("torque_limit", &RunSpec::torque_limit)
      .def_rw("adapt", &RunSpec::adapt);

  nb::class_<StepFailure>(m, "StepFailure")
      .def_ro("t", &StepFailure::t)
      .def_ro("tried", &StepFailure::tried)
      .def_ro("h", &StepFailure::h)
      .def_ro("norm", &StepFailure::norm)
      .def_ro("rejections", &StepFailure::rejections)
      .def_ro("y", &StepFailure::y)
      .def_ro("ratio", &StepFailure::ratio)
      .def_ro("stages", &StepFailure::stages);

  nb::class_<IntegrationStats>(m, "IntegrationStats")
      .def_ro("accepted", &IntegrationStats::accepted)
      .def_ro("rejected", &IntegrationStats::rejected)
      .def_ro("evaluations", &IntegrationStats::evaluations)
      .def_ro("smallest_step", &IntegrationStats::smallest_step)
      .def_ro("largest_step", &IntegrationStats::largest_step);

  nb::class_<RunOutput>(m, "RunOutput")
      .def_ro("status", &RunOutput::status)
      .def_ro("rows", &RunOutput::rows)
      .def_ro("q", &RunOutput::q)
      .def_ro("v", &RunOutput::v)
      .def_ro("tau", &RunOutput::tau)
      .def_ro("tau_cmd", &RunOutput::tau_cmd)
      .def_ro("q_read", &RunOutput::q_read)
      .def_ro("v_read", &RunOutput::v_read)
      .def_ro("gains", &RunOutput::gains)
      .def_ro("failure", &RunOutput::failure)
      .def_ro("stats", &RunOutput::stats)
      .def_ro("final_state", &RunOutput::final_state)
      .def_ro("payload_mass", &RunOutput::payload_mass)
      .def_ro("hydraulics", &RunOutput::hydraulics)
      .def_ro("plant_state", &RunOutput::plant_state)
      .def_ro("plant_command", &RunOutput::plant_command);
  m.attr("FINISHED") = static_cast<int>(RunOutput::FINISHED);
  m.attr("LEFT_LIMITS") = static_cast<int>(RunOutput::LEFT_LIMITS);
  m.attr("STEP_FAILED") = static_cast<int>(RunOutput::STEP_FAILED);

  m.def(
      "simulate",
      [](const RunSpec& spec) {
        nb::gil_scoped_release release;
        return simulate(spec);
      },
      "spec"_a, "Run one specification to its end, or to its first divergence, with the GIL released.");
  m.def(
      "simulate_batch",
      [](const nb::list& specs, int threads) {
        std::vector<const RunSpec*> pointers;
        for (nb::handle item : specs) pointers.push_back(nb::cast<const RunSpec*>(item));
        nb::gil_scoped_release release;
        return simulate_batch(pointers, threads);
      },
      "specs"_a, "threads"_a, "Run many specifications on a pool of threads, with the GIL released.");
  m.def(
      "reference_table",
      [](const ReferenceSpec& reference, const Vector& times) {
        check_reference(reference, reference.dof());
        const Eigen::Index n = reference.dof();
        RowMatrix q(times.size(), n), v(times.size(), n), a(times.size(), n);
        ReferenceSample sample(static_cast<int>(n));
        for (Eigen::Index k = 0; k < times.size(); ++k) {
          sample_reference(reference, times[k], sample);
          q.row(k) = sample.q.transpose();
          v.row(k) = sample.v.transpose();
          a.row(k) = sample.a.transpose();
        }
        return std::make_tuple(q, v, a);
      },
      "reference"_a, "times"_a, "q_d, q_d', q_d'' at each time, as the kernel samples them (for tests).");
  m.def("pinocchio_floor", &pinocchio_floor, "plant"_a, "nominal"_a, "q"_a, "v"_a, "tau"_a,
        "evaluations"_a, "Two rnea and one aba per evaluation and nothing else: the kernel's floor.");
}
