// The binding of the real-time controller step (nnsmc/controllers/controller_step.hpp): the compiled
// class that nnsmc_pin.realtime.CompiledStep drives; then the plant link's ends, its codec (for the
// tests of nnsmc_pin.realtime.frames) and the plant server (bind_plant_link). Its records (ControllerStepSpec, StepCounters)
// and enums are bound with the others' in bindings.cpp. Every call that steps releases the GIL; the
// vectors cross without copies (q, v as read-only references to float64 arrays, tau written into
// the caller's array), so a step from Python allocates nothing in C++.
#include <stdexcept>
#include <string>

#include <nanobind/eigen/dense.h>
#include <nanobind/nanobind.h>
#include <nanobind/stl/shared_ptr.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/unique_ptr.h>
#include <nanobind/stl/variant.h>

#include "nnsmc/controllers/controller_step.hpp"
#include "nnsmc/realtime/plant_link.hpp"
#include "nnsmc/realtime/plant_server.hpp"
#include "nnsmc/realtime/loop_runner.hpp"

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

namespace {

// A timeout in seconds (< 0: without bound) in nanoseconds.
std::int64_t timeout_ns(double seconds) { return seconds < 0.0 ? -1 : static_cast<std::int64_t>(seconds * 1e9); }

// The frame's bytes, or None (a timeout, or only refused bytes: the counters say which).
template <class Frame>
nb::object frame_bytes(LinkRead read, const Frame& frame) {
  if (read != LinkRead::FRAME) return nb::none();
  std::uint8_t bytes[kSensorFrameBytes];
  encode(frame, bytes);
  const std::size_t size = std::is_same_v<Frame, SensorFrame> ? kSensorFrameBytes : kCommandFrameBytes;
  return nb::bytes(reinterpret_cast<const char*>(bytes), size);
}

// Bytes a Python codec made into a frame; ValueError (the project's FrameError in Python) if refused.
template <class Frame>
Frame from_bytes(const nb::bytes& data) {
  Frame frame;
  const FrameCheck check = decode(reinterpret_cast<const std::uint8_t*>(data.c_str()), data.size(), frame);
  if (check != FrameCheck::OK)
    throw std::invalid_argument("the frame's bytes are refused (" + std::to_string(static_cast<int>(check)) +
                                ", a FrameCheck); encode it with nnsmc_pin.realtime.frames");
  return frame;
}

void fill(LinkArray& out, const Vector& x) {
  out.fill(0.0);
  for (Eigen::Index i = 0; i < x.size() && i < kMaxLinkJoints; ++i) out[i] = x[i];
}

}  // namespace

void bind_plant_link(nb::module_& m) {
  nb::register_exception_translator([](const std::exception_ptr& p, void*) {
    try {
      std::rethrow_exception(p);
    } catch (const LinkError& e) {
      PyErr_SetString(PyExc_ConnectionError, e.what());  // the Python face raises the project's LinkError
    }
  });
  nb::enum_<FrameCheck>(m, "FrameCheck")
      .value("OK", FrameCheck::OK)
      .value("SIZE", FrameCheck::SIZE)
      .value("MAGIC", FrameCheck::MAGIC)
      .value("VERSION", FrameCheck::VERSION)
      .value("JOINTS", FrameCheck::JOINTS)
      .value("FLAGS", FrameCheck::FLAGS)
      .value("RESERVED", FrameCheck::RESERVED);
  m.attr("SENSOR_FRAME_BYTES") = kSensorFrameBytes;
  m.attr("COMMAND_FRAME_BYTES") = kCommandFrameBytes;
  m.def(
      "encode_sensor_frame",
      [](int n, int flags, std::uint64_t sequence, double t, const Vector& q, const Vector& v, const Vector& p_a,
         const Vector& p_b) {
        SensorFrame f;
        f.n = static_cast<std::uint8_t>(n);
        f.flags = static_cast<std::uint8_t>(flags);
        f.sequence = sequence;
        f.t = t;
        fill(f.q, q);
        fill(f.v, v);
        fill(f.p_a, p_a);
        fill(f.p_b, p_b);
        std::uint8_t bytes[kSensorFrameBytes];
        encode(f, bytes);
        return nb::bytes(reinterpret_cast<const char*>(bytes), sizeof(bytes));
      },
      "n"_a, "flags"_a, "sequence"_a, "t"_a, "q"_a, "v"_a, "p_a"_a, "p_b"_a, "The C++ codec's sensor frame (tests).");
  m.def(
      "encode_command_frame",
      [](int n, int flags, std::uint64_t sequence, int status, const Vector& tau) {
        CommandFrame f;
        f.n = static_cast<std::uint8_t>(n);
        f.flags = static_cast<std::uint8_t>(flags);
        f.sequence = sequence;
        f.status = status;
        fill(f.tau, tau);
        std::uint8_t bytes[kCommandFrameBytes];
        encode(f, bytes);
        return nb::bytes(reinterpret_cast<const char*>(bytes), sizeof(bytes));
      },
      "n"_a, "flags"_a, "sequence"_a, "status"_a, "tau"_a, "The C++ codec's command frame (tests).");
  m.def(
      "check_frame",
      [](const nb::bytes& data, bool sensor) {
        const auto* bytes = reinterpret_cast<const std::uint8_t*>(data.c_str());
        SensorFrame s;
        CommandFrame c;
        return sensor ? decode(bytes, data.size(), s) : decode(bytes, data.size(), c);
      },
      "data"_a, "sensor"_a, "What the C++ decoder says of the bytes (a FrameCheck).");

  nb::class_<ControllerEnd>(m, "ControllerEnd")
      .def(
          "read_sensor",
          [](ControllerEnd& end, double timeout) {
            SensorFrame frame;
            LinkRead read;
            {
              nb::gil_scoped_release release;
              read = end.read_sensor(frame, timeout_ns(timeout));
            }
            return frame_bytes(read, frame);
          },
          "timeout"_a, "The newest sensor frame's bytes within timeout [s] (0: poll, < 0: no bound), or None.")
      .def(
          "write_command",
          [](ControllerEnd& end, const nb::bytes& data) {
            const CommandFrame frame = from_bytes<CommandFrame>(data);
            nb::gil_scoped_release release;
            return end.write_command(frame);
          },
          "data"_a, "Send a command frame's bytes; False if not sent (counted).")
      .def_prop_ro("counters", [](const ControllerEnd& end) { return end.counters(); });
  nb::class_<PlantEnd>(m, "PlantEnd")
      .def(
          "read_command",
          [](PlantEnd& end, double timeout) {
            CommandFrame frame;
            LinkRead read;
            {
              nb::gil_scoped_release release;
              read = end.read_command(frame, timeout_ns(timeout));
            }
            return frame_bytes(read, frame);
          },
          "timeout"_a, "The newest command frame's bytes within timeout [s] (0: poll, < 0: no bound), or None.")
      .def(
          "write_sensor",
          [](PlantEnd& end, const nb::bytes& data) {
            const SensorFrame frame = from_bytes<SensorFrame>(data);
            nb::gil_scoped_release release;
            return end.write_sensor(frame);
          },
          "data"_a, "Send a sensor frame's bytes; False if not sent (counted).")
      .def_prop_ro("counters", [](const PlantEnd& end) { return end.counters(); });
  nb::class_<InProcessLink>(m, "InProcessLink")
      .def(nb::init<>())
      .def_prop_ro("controller", &InProcessLink::controller, nb::rv_policy::reference_internal)
      .def_prop_ro("plant", &InProcessLink::plant, nb::rv_policy::reference_internal);
  m.def("open_plant_end", &open_plant_end, "address"_a,
        "The plant's end of shm:NAME or udp:PORT[:PORT] (ConnectionError naming the problem).");
  m.def("open_controller_end", &open_controller_end, "address"_a,
        "The controller's end of shm:NAME or udp:PORT[:PORT] (ConnectionError naming the problem).");
  m.def(
      "serve_plant",
      [](const PlantServerSpec& spec, PlantEnd& link, BatchProgress* progress) {
        nb::gil_scoped_release release;
        return serve_plant(spec, link, progress);
      },
      "spec"_a, "link"_a, "progress"_a = nb::none(),
      "Serve spec's plant over link until the run ends, the GIL released; progress (a BatchProgress) counts "
      "the periods served and cancels the run from another thread.");
}

void bind_loop_runner(nb::module_& m) {
  nb::class_<LoopControl>(m, "LoopControl")
      .def(nb::init<>())
      .def_prop_ro("periods", [](const LoopControl& c) { return c.periods.load(std::memory_order_relaxed); },
                   "Periods the loop has run so far.")
      .def("stop", [](LoopControl& c) { c.stop.store(true, std::memory_order_relaxed); },
           "End the loop at its next period (it sends STOP and drains its log).");
  nb::class_<LoopRunner>(m, "LoopRunner")
      .def(nb::init<const LoopSpec&, ControllerStep&, ControllerEnd&>(), "spec"_a, "step"_a, "link"_a,
           nb::keep_alive<1, 3>(), nb::keep_alive<1, 4>(),
           "The loop of spec over step and the link's controller end (ValueError for a bad spec; "
           "RuntimeError if the log cannot be created).")
      .def("run", &LoopRunner::run, "control"_a = nb::none(), nb::call_guard<nb::gil_scoped_release>(),
           "Run the loop to its end, the GIL released; control (a LoopControl) stops it from another thread.");
}
