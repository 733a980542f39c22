// A controller exported by nnsmc-pin, run against the kernel's plant by a C++ program that links the
// installed library and nothing of Python: what a user's driver or simulator does with a
// ControllerStep. It reads a step record file (nnsmc-pin export-step) and a run record file
// (nnsmc-pin export-run) for the plant, steps them `periods` control periods (1,000 by default)
// and prints the final tracking error and the step's counters. The exit code is nonzero on any
// fault of the step or the plant.
//
//   controller_loop STEP_FILE RUN_FILE [PERIODS]
#include <cmath>
#include <cstdio>
#include <exception>
#include <string>
#include <variant>
#include <vector>

#include "nnsmc/plant/plant.hpp"
#include "nnsmc/controllers/controller_step.hpp"
#include "nnsmc/realtime/record_file.hpp"

namespace {

void print_vector(const char* name, const nnsmc::Vector& x) {
  std::printf("%s", name);
  for (Eigen::Index i = 0; i < x.size(); ++i) std::printf(" %.17g", x[i]);
  std::printf("\n");
}

int run(const std::string& step_file, const std::string& run_file, long periods) {
  std::vector<std::string> notes;
  const auto step_spec = nnsmc::load_record<nnsmc::ControllerStepSpec>(step_file, &notes);
  const auto run = nnsmc::load_record<nnsmc::RunSpec>(run_file, &notes);
  for (const auto& note : notes) std::printf("note: %s\n", note.c_str());
  const auto* drive = std::get_if<nnsmc::SampledTorqueDrive>(&run.drive);
  if (drive == nullptr) {
    std::fprintf(stderr, "%s: its plant is not torque sources in the sampled mode (export a sampled scenario "
                 "such as paper-exp)\n", run_file.c_str());
    return 2;
  }
  if (run.dt != step_spec.dt) {
    std::fprintf(stderr, "the step's period %g s is not the run's %g s\n", step_spec.dt, run.dt);
    return 2;
  }

  nnsmc::ControllerStep step(step_spec);  // owns a copy of its record; neither copied nor moved
  nnsmc::Plant plant(run.plant);          // the true robot: payload, friction, aba
  nnsmc::TorqueSources sources(plant, run.plant.actuators, step.nv());
  const int n = step.nv();
  nnsmc::Vector q = run.q0, v = run.v0, tau(n), error(n);
  nnsmc::StepFailure failure;
  size_t change = plant.load_payload_at_step(0, 0);
  sources.start();
  for (long k = 0; k < periods; ++k) {
    const double t = static_cast<double>(k) * run.dt;
    const nnsmc::StepStatus status = step.step(t, q, v, tau);  // the driver's sensor frame in, a command out
    if (nnsmc::faulted(status)) {
      std::fprintf(stderr, "period %ld (t = %g s): the step faulted with status %d and sent its safe command\n",
                   k, t, static_cast<int>(status));
      return 3;
    }
    error = step.reference().q - q;
    if (k == periods - 1) {  // the last frame: what the run's log holds in its last row
      print_vector("last q [rad]:", q);
      print_vector("last tau [N m]:", sources.hold(tau, run.dt));
    } else {
      sources.hold(tau, run.dt);
    }
    change = plant.load_payload_at_step(k, change);
    if (!sources.advance(t, q, v, run.dt, drive->substeps, failure)) {
      std::fprintf(stderr, "period %ld (t = %g s): the plant's step failed\n", k, t);
      return 4;
    }
  }
  const nnsmc::StepCounters& c = step.counters();
  std::printf("periods: %ld of %g s\n", periods, run.dt);
  print_vector("final tracking error q_d - q [rad]:", error);
  std::printf("largest |error| [rad]: %.6g\n", error.cwiseAbs().maxCoeff());
  std::printf("counters: steps %ld late %ld missed_periods %ld non_finite_state %ld out_of_range %ld "
              "non_finite_reference %ld time_jump %ld non_finite_torque %ld\n",
              c.steps, c.late, c.missed_periods, c.non_finite_state, c.out_of_range, c.non_finite_reference,
              c.time_jump, c.non_finite_torque);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 3 || argc > 4) {
    std::fprintf(stderr, "usage: %s STEP_FILE RUN_FILE [PERIODS]\n", argv[0]);
    return 2;
  }
  try {
    const long periods = argc == 4 ? std::stol(argv[3]) : 1000;
    if (periods < 1) throw std::invalid_argument("PERIODS must be at least 1");
    return run(argv[1], argv[2], periods);
  } catch (const std::exception& e) {  // a record file that does not read, a record the step refuses
    std::fprintf(stderr, "error: %s\n", e.what());
    return 2;
  }
}
