// The simulation's translation unit: the closed loop (simulation/simulator.hpp) with its integrators
// and references, the checks of a run specification (simulation/run_checks.hpp), and the thread pool
// of a batch.
#include <algorithm>
#include <atomic>
#include <exception>
#include <stdexcept>
#include <thread>
#include <variant>
#include <vector>

#include "nnsmc/model/dynamics.hpp"
#include "nnsmc/simulation/run_checks.hpp"
#include "nnsmc/simulation/simulator.hpp"
#include "nnsmc/trajectory/trajectory.hpp"

namespace nnsmc {

Eigen::Index reference_dof(const ReferenceSpec& r) {
  return std::visit([](const auto& kind) { return reference_dof(kind); }, r);
}

void sample_reference(const ReferenceSpec& r, double t, ReferenceSample& out) {
  std::visit([&](const auto& kind) { sample_reference(kind, t, out); }, r);
}

void check_reference(const ReferenceSpec& r, Eigen::Index n) {
  std::visit([&](const auto& kind) { check_reference(kind, n); }, r);
}

std::vector<RunOutput> simulate_batch(const std::vector<const RunSpec*>& specs, int threads,
                                      BatchProgress* progress) {
  for (const RunSpec* spec : specs) check_spec(*spec);
  std::vector<RunOutput> outputs(specs.size());
  std::vector<std::exception_ptr> errors(specs.size());
  std::atomic<size_t> next{0};
  auto worker = [&]() {
    for (size_t i = next++; i < specs.size(); i = next++) {
      try {
        outputs[i] = Simulation(*specs[i], progress).run();
      } catch (...) {
        errors[i] = std::current_exception();
      }
    }
  };
  const int count = std::max(1, std::min<int>(threads, static_cast<int>(specs.size())));
  std::vector<std::thread> pool;
  for (int i = 1; i < count; ++i) pool.emplace_back(worker);
  worker();
  for (auto& thread : pool) thread.join();
  for (const auto& error : errors)
    if (error) std::rethrow_exception(error);
  return outputs;
}

void pinocchio_work(const RobotModel& plant, const RobotModel& nominal, const Vector& q, const Vector& v,
                    const Vector& tau, long evaluations) {
  Dynamics forward(plant), inverse(nominal);
  Vector a(q.size());
  for (long i = 0; i < evaluations; ++i) {
    inverse.computed_torque(q, v, tau, v, a);
    a = forward.forward(q, v, a);
  }
}

}  // namespace nnsmc
