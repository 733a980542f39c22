// The binding layer of the kernel: a nanobind class for each struct of the run specification and of
// its output, generated from the struct's one field list (NNSMC_FIELDS, fields.hpp), and the entry
// points. No physics and no field names here (see the headers in nnsmc/).
#include <string>
#include <tuple>
#include <vector>

#include <nanobind/eigen/dense.h>
#include <nanobind/nanobind.h>
#include <nanobind/stl/optional.h>
#include <nanobind/stl/shared_ptr.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/tuple.h>
#include <nanobind/stl/variant.h>
#include <nanobind/stl/vector.h>

#include "nnsmc/model/dynamics.hpp"
#include "nnsmc/controllers/controller_step_spec.hpp"
#include "nnsmc/realtime/plant_server_spec.hpp"
#include "nnsmc/realtime/loop_runner_spec.hpp"
#include "nnsmc/realtime/record_file.hpp"
#include "nnsmc/simulation/simulator_spec.hpp"

namespace nb = nanobind;
using namespace nb::literals;
using namespace nnsmc;

void bind_realtime_step(nb::module_& m);  // bindings_realtime.cpp
void bind_plant_link(nb::module_& m);     // bindings_realtime.cpp
void bind_loop_runner(nb::module_& m);    // bindings_realtime.cpp

namespace {

// The bare rigid-body work of one closed-loop evaluation, the computed torque (two rnea) and the
// forward dynamics (aba), `evaluations` times, by each model's dynamics (Pinocchio or generated).
void pinocchio_floor(const RobotModel& plant, const RobotModel& nominal, const Vector& q,
                     const Vector& v, const Vector& tau, long evaluations) {
  nb::gil_scoped_release release;
  pinocchio_work(plant, nominal, q, v, tau, evaluations);
}

// The Python class of struct T: a default constructor, an attribute per declared field, and the
// tuple `fields` of their names, which the copier (nnsmc_pin.boundary) matches by name.
template <class T>
void bind_struct(nb::module_& m) {
  nb::class_<T> cls(m, Fields<T>::name);
  cls.def(nb::init<>());
  nb::list names;
  Fields<T>::each([&](const char* name, auto member) {
    cls.def_rw(name, member);
    names.append(name);
  });
  cls.attr("fields") = nb::tuple(names);
}

// A record file's writer and reader of one kind (realtime/record_file.hpp): save_record(record,
// path) and load_NAME(path) -> (record, notes), the GIL released while the file is read or written.
template <class Record>
void bind_record_file(nb::module_& m, const char* load) {
  m.def(
      "save_record",
      [](const Record& record, const std::string& path) {
        nb::gil_scoped_release release;
        save_record(record, path);
      },
      "record"_a, "path"_a, "Write a record file (ValueError for a value it cannot hold, RuntimeError for the file).");
  m.def(
      load,
      [](const std::string& path) {
        std::vector<std::string> notes;
        Record record;
        {
          nb::gil_scoped_release release;
          record = load_record<Record>(path, &notes);
        }
        return std::make_tuple(std::move(record), std::move(notes));
      },
      "path"_a,
      "Read a record file: (record, notes); ValueError naming what is wrong with the file, notes saying "
      "which model lost its generated library.");
}

template <class... T>
void bind_structs(nb::module_& m) {
  (bind_struct<T>(m), ...);
}

// Every alternative of a closed set (monostate is None in Python).
template <class>
struct Alternatives;
template <class... T>
struct Alternatives<std::variant<T...>> {
  static void bind(nb::module_& m) {
    (
        [&] {
          if constexpr (!std::is_same_v<T, std::monostate>) bind_struct<T>(m);
        }(),
        ...);
  }
};

}  // namespace

NB_MODULE(_core, m) {
  m.doc() = "The compiled run kernel of nnsmc-pin (see nnsmc_pin.simulation.native).";
  m.def("pinocchio_version", []() { return std::string(PINOCCHIO_VERSION); });
  m.def("compiler", []() { return std::string(NNSMC_COMPILER); }, "The compiler that built the kernel.");

  nb::class_<RobotModel>(m, "Model")
      .def(nb::init<const std::string&>(), "serialized"_a)
      .def_prop_ro("nv", &RobotModel::nv)
      .def_prop_ro("generated", [](const RobotModel& model) { return model.generated != nullptr; })
      .def_prop_ro("text", [](const RobotModel& model) { return model.text; }, "The Pinocchio text it was read from.")
      .def(
          "use_generated",
          [](RobotModel& model, std::shared_ptr<GeneratedLibrary> library) { model.use_generated(std::move(library)); },
          "library"_a, "Evaluate by a generated library of this model's structure.");

  nb::class_<GeneratedLibrary>(m, "GeneratedLibrary")
      .def(nb::init<const std::string&, const std::string&>(), "path"_a, "key"_a,
           "Load the library at path, generated for the structure key names (RuntimeError if it does "
           "not load or carries another key).");

  // The kernel's rigid-body terms of one model, for the tests of the generated dynamics.
  nb::class_<Dynamics>(m, "Dynamics")
      .def(nb::init<const RobotModel&>(), "model"_a, nb::keep_alive<1, 2>())
      .def_prop_ro("generated", &Dynamics::generated)
      .def("forward", [](Dynamics& d, const Vector& q, const Vector& v, const Vector& tau) { return Vector(d.forward(q, v, tau)); })
      .def("computed_torque",
           [](Dynamics& d, const Vector& q, const Vector& w, const Vector& a, const Vector& h) {
             Vector tau;
             d.computed_torque(q, w, a, h, tau);
             return tau;
           })
      .def("mass", [](Dynamics& d, const Vector& q) { return Matrix(d.mass(q)); })
      .def("coriolis", [](Dynamics& d, const Vector& q, const Vector& v) { return Matrix(d.coriolis(q, v)); })
      .def("gravity", [](Dynamics& d, const Vector& q) { return Vector(d.gravity(q)); })
      .def("minverse", [](Dynamics& d, const Vector& q) { return Matrix(d.minverse(q)); })
      .def("regressor", [](Dynamics& d, const Vector& q, const Vector& w, const Vector& a, const Vector& h) {
        return Matrix(d.regressor(q, w, a, h));
      });

  bind_structs<ActuatorSpec, PayloadAttachment, PayloadChanges, JointFriction, PlantSpec>(m);
  nb::enum_<InnerLoopMode>(m, "InnerLoopMode")
      .value("TORQUE", InnerLoopMode::TORQUE)
      .value("DIRECT", InnerLoopMode::DIRECT)
      .value("VALVE", InnerLoopMode::VALVE);
  bind_structs<FluidSpec, ValveSpec, InnerLoopSpec, CylinderSpec, ActuatorArrays, SealFrictionArrays, PortValveSpec,
               SupplySpec, StepControlSpec, StepSpec, HydraulicSpec, HydraulicLog, HydraulicState>(m);
  Alternatives<AdaptationStep>::bind(m);
  Alternatives<SensitivitySpec>::bind(m);
  bind_structs<AdaptationSpec, ControllerSpec>(m);
  Alternatives<ControllerLaw>::bind(m);
  Alternatives<ControllerState>::bind(m);
  Alternatives<ReferenceSpec>::bind(m);
  bind_struct<ErrorControlSpec>(m);
  nb::enum_<DormandPrinceRestart>(m, "DormandPrinceRestart")
      .value("EACH_INSTANT", DormandPrinceRestart::EACH_INSTANT)
      .value("AT_JUMPS", DormandPrinceRestart::AT_JUMPS);
  Alternatives<IntegratorSpec>::bind(m);
  Alternatives<DriveSpec>::bind(m);
  nb::enum_<RigidBodyTerms>(m, "RigidBodyTerms")
      .value("PINOCCHIO", RigidBodyTerms::PINOCCHIO)
      .value("GENERATED", RigidBodyTerms::GENERATED);
  bind_structs<MeasurementSpec, RunSpec, StepFailure, IntegrationStats, RunOutput>(m);
  m.attr("FINISHED") = static_cast<int>(RunOutput::FINISHED);
  m.attr("LEFT_LIMITS") = static_cast<int>(RunOutput::LEFT_LIMITS);
  m.attr("STEP_FAILED") = static_cast<int>(RunOutput::STEP_FAILED);
  m.attr("CANCELLED") = static_cast<int>(RunOutput::CANCELLED);
  nb::class_<BatchProgress>(m, "BatchProgress")
      .def(nb::init<>())
      .def_prop_ro("periods", [](const BatchProgress& p) { return p.periods.load(std::memory_order_relaxed); },
                   "Control periods done so far, all runs of the batch (updated every few periods).")
      .def("cancel", [](BatchProgress& p) { p.cancelled.store(true, std::memory_order_relaxed); },
           "Stop every run of the batch at its next check (status CANCELLED).");
  m.def(
      "simulate_batch",
      [](const nb::list& specs, int threads, BatchProgress* progress) {
        std::vector<const RunSpec*> pointers;
        for (nb::handle item : specs) pointers.push_back(nb::cast<const RunSpec*>(item));
        nb::gil_scoped_release release;
        return simulate_batch(pointers, threads, progress);
      },
      "specs"_a, "threads"_a, "progress"_a = nb::none(),
      "Run many specifications on a pool of threads, with the GIL released; progress (a "
      "BatchProgress, optional) counts their periods and cancels them from another thread.");
  m.def(
      "reference_table",
      [](const ReferenceSpec& reference, const Vector& times) {
        const Eigen::Index n = reference_dof(reference);
        check_reference(reference, n);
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
  nb::enum_<SafeCommand>(m, "SafeCommand")
      .value("GRAVITY_HOLD", SafeCommand::GRAVITY_HOLD)
      .value("ZERO", SafeCommand::ZERO);
  nb::enum_<StepStatus>(m, "StepStatus")
      .value("OK", StepStatus::OK)
      .value("LATE", StepStatus::LATE)
      .value("NON_FINITE_STATE", StepStatus::NON_FINITE_STATE)
      .value("OUT_OF_RANGE", StepStatus::OUT_OF_RANGE)
      .value("NON_FINITE_REFERENCE", StepStatus::NON_FINITE_REFERENCE)
      .value("TIME_JUMP", StepStatus::TIME_JUMP)
      .value("NON_FINITE_TORQUE", StepStatus::NON_FINITE_TORQUE);
  bind_structs<ControllerStepSpec, StepCounters>(m);
  bind_realtime_step(m);
  nb::enum_<ServeMode>(m, "ServeMode").value("LOCKSTEP", ServeMode::LOCKSTEP).value("REAL_TIME", ServeMode::REAL_TIME);
  nb::enum_<ServeEnd>(m, "ServeEnd")
      .value("FINISHED", ServeEnd::FINISHED)
      .value("STOPPED", ServeEnd::STOPPED)
      .value("NO_COMMAND", ServeEnd::NO_COMMAND)
      .value("FAULT", ServeEnd::FAULT)
      .value("CANCELLED", ServeEnd::CANCELLED);
  bind_structs<LinkCounters, RealtimeRequest, RealtimeGrants, PlantServerSpec, PlantServerOutput>(m);
  bind_plant_link(m);
  bind_structs<LatencySummary, LoopLogStats, LoopSpec, LoopReport>(m);
  bind_loop_runner(m);
  bind_record_file<RunSpec>(m, "load_run_spec");
  bind_record_file<ControllerStepSpec>(m, "load_step_spec");
  m.def("record_kind", &record_kind, "path"_a, "The kind of the record in a record file (its root struct's name).");
  m.def("pinocchio_floor", &pinocchio_floor, "plant"_a, "nominal"_a, "q"_a, "v"_a, "tau"_a,
        "evaluations"_a, "Two rnea and one aba per evaluation and nothing else: the kernel's floor.");
}
