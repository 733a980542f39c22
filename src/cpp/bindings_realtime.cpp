// The binding of the real-time controller step (nnsmc/controllers/controller_step.hpp): the compiled
// class that nnsmc_pin.realtime.CompiledStep drives. Its records (ControllerStepSpec, StepCounters)
// and enums are bound with the others' in bindings.cpp. Every call that steps releases the GIL; the
// vectors cross without copies (q, v as read-only references to float64 arrays, tau written into
// the caller's array), so a step from Python allocates nothing in C++.
#include <stdexcept>
#include <string>

#include <nanobind/eigen/dense.h>
#include <nanobind/nanobind.h>
#include <nanobind/stl/shared_ptr.h>
#include <nanobind/stl/variant.h>

#include "nnsmc/controllers/controller_step.hpp"

namespace nb = nanobind;
using namespace nb::literals;
using namespace nnsmc;

namespace {

using In = Eigen::Ref<const Vector>;
using Out = Eigen::Ref<Vector>;

// Sizes are checked with the GIL held: a ConfigurationError (nnsmc_pin.exceptions) naming the array,
// its size and the expected one; the step itself then cannot fail.
void check_sizes(const ControllerStep& step, const In& q, const In& v, const Out& tau) {
  const Eigen::Index n = step.nv();
  for (const auto& [name, size] : {std::pair<const char*, Eigen::Index>{"q", q.size()}, {"v", v.size()},
                                   {"out", tau.size()}})
    if (size != n) {
      const std::string message = std::string(name) + " has " + std::to_string(size) + " entries, expected " +
                                  std::to_string(n) + " (one per joint): give float64 arrays of the model's nv";
      nb::object error = nb::module_::import_("nnsmc_pin.exceptions").attr("ConfigurationError");
      PyErr_SetString(error.ptr(), message.c_str());
      throw nb::python_error();
    }
}

}  // namespace

void bind_realtime_step(nb::module_& m) {
  nb::class_<ControllerStep>(m, "ControllerStep")
      .def(nb::init<const ControllerStepSpec&>(), "spec"_a,
           "The step of spec's law, with its own copy of spec (ValueError naming a wrong field).")
      .def(
          "step",
          [](ControllerStep& s, double t, In q, In v, Out out) {
            check_sizes(s, q, v, out);
            nb::gil_scoped_release release;
            return static_cast<int>(s.step(t, q, v, out));
          },
          "t"_a, "q"_a, "v"_a, "out"_a.noconvert(),
          "One period at t [s] for the measured q, v: writes the command [N m] into out (float64, "
          "contiguous, nv) and returns the StepStatus value (an int).")
      .def(
          "command",
          [](ControllerStep& s, double t, In q, In v, Out out) {
            check_sizes(s, q, v, out);
            nb::gil_scoped_release release;
            return static_cast<int>(s.command(t, q, v, out));
          },
          "t"_a, "q"_a, "v"_a, "out"_a.noconvert(), "The first half of step(): the command, no update.")
      .def("adapt", &ControllerStep::adapt, nb::call_guard<nb::gil_scoped_release>(),
           "The second half of step(): the law's update of the last non-faulted command.")
      .def("resume", &ControllerStep::resume, "t"_a, "Clear a latched TIME_JUMP: the next step at t is on time.")
      .def_prop_ro("law_torque", [](const ControllerStep& s) { return Vector(s.law_torque()); },
                   "The law's torque of the last command, before the limits [N m] (a copy).")
      .def_prop_ro("command_sent", [](const ControllerStep& s) { return Vector(s.command_sent()); },
                   "The last command written [N m] (a copy).")
      .def_prop_ro("reference_q", [](const ControllerStep& s) { return Vector(s.reference().q); })
      .def_prop_ro("status", [](const ControllerStep& s) { return static_cast<int>(s.status()); })
      .def_prop_ro("latched", &ControllerStep::latched)
      .def_prop_ro("counters", [](const ControllerStep& s) { return s.counters(); })
      .def("reset_counters", &ControllerStep::reset_counters)
      .def_prop_ro("nv", &ControllerStep::nv)
      .def_prop_ro("gain_width", &ControllerStep::gain_width)
      .def("gains",
           [](const ControllerStep& s) {
             Vector row(s.gain_width());
             s.log_gains(row.data());
             return row;
           },
           "The adapted gains as one row of the simulator's log.")
      .def("state", &ControllerStep::state, "The adapted state (None for a law that does not adapt).")
      .def("restore", &ControllerStep::restore, "state"_a,
           "Take an adapted state (a warm start); ValueError for another law's state, wrong sizes or values outside "
           "the law's bounds.");
}
