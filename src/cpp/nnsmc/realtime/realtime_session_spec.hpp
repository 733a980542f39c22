// The real-time requests a loop makes of the operating system, and its answers: declarations only.
// The implementation is nnsmc/realtime/realtime_session.hpp; the Python twin
// nnsmc_pin/realtime/realtime_session.py.
#pragma once

#include <string>

#include "nnsmc/fields.hpp"

namespace nnsmc {

// What a loop asks for its thread: SCHED_FIFO at `priority` (0: do not ask), mlockall (current
// and future pages), the thread on CPU `cpu` (-1: do not pin).
struct RealtimeRequest {
  int priority = 80;
  bool lock_memory = true;
  int cpu = -1;
};
NNSMC_FIELDS(RealtimeRequest, priority, lock_memory, cpu)

// The operating system's answers to the requests: "granted ..." or why not, one line each.
struct RealtimeGrants {
  std::string scheduler, memory, affinity;
};
NNSMC_FIELDS(RealtimeGrants, scheduler, memory, affinity)

}  // namespace nnsmc
