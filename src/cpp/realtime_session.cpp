// The real-time session's translation unit (realtime/realtime_session.hpp): the operating system's
// real-time requests for the calling thread, and their undoing.
#include <algorithm>
#include <cerrno>
#include <cstring>
#include <string>

#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>

#include "nnsmc/realtime/realtime_session.hpp"

namespace nnsmc {

namespace {

// The stack the loop will use, touched once, so that its pages are there (and locked) before it runs.
void prefault_stack() {
  volatile unsigned char stack[256 * 1024];
  for (size_t i = 0; i < sizeof stack; i += 4096) stack[i] = 0;
}

}  // namespace

RealtimeSession::RealtimeSession(const RealtimeRequest& spec) {
  if (spec.priority > 0) {
    sched_param old{};
    pthread_getschedparam(pthread_self(), &old_policy_, &old);
    old_priority_ = old.sched_priority;
    sched_param wanted{};
    wanted.sched_priority = spec.priority;
    const int rc = pthread_setschedparam(pthread_self(), SCHED_FIFO, &wanted);
    scheduled_ = rc == 0;
    grants_.scheduler = scheduled_ ? "granted: SCHED_FIFO priority " + std::to_string(spec.priority)
                                   : "not granted: SCHED_FIFO priority " + std::to_string(spec.priority) + ": " +
                                         std::strerror(rc) +
                                         " (needs CAP_SYS_NICE, or an rtprio limit: ulimit -r)";
  } else {
    grants_.scheduler = "not asked (priority 0): the default scheduler";
  }
  if (spec.lock_memory) {
    locked_ = ::mlockall(MCL_CURRENT | MCL_FUTURE) == 0;
    grants_.memory = locked_ ? "granted: mlockall(MCL_CURRENT | MCL_FUTURE)"
                             : std::string("not granted: mlockall: ") + std::strerror(errno) +
                                   " (needs CAP_IPC_LOCK, or a memlock limit: ulimit -l)";
  } else {
    grants_.memory = "not asked: pages may be swapped out";
  }
  if (spec.cpu >= 0) {
    cpu_set_t old, wanted;
    CPU_ZERO(&wanted);
    CPU_SET(spec.cpu, &wanted);
    pthread_getaffinity_np(pthread_self(), sizeof old, &old);
    std::memcpy(old_affinity_, &old, std::min(sizeof old, sizeof old_affinity_));
    const int rc = pthread_setaffinity_np(pthread_self(), sizeof wanted, &wanted);
    pinned_ = rc == 0;
    grants_.affinity = pinned_ ? "granted: CPU " + std::to_string(spec.cpu)
                               : "not granted: CPU " + std::to_string(spec.cpu) + ": " + std::strerror(rc);
  } else {
    grants_.affinity = "not asked (cpu -1): any CPU";
  }
  prefault_stack();
}

RealtimeSession::~RealtimeSession() {
  if (scheduled_) {
    sched_param old{};
    old.sched_priority = old_priority_;
    pthread_setschedparam(pthread_self(), old_policy_, &old);
  }
  if (locked_) ::munlockall();
  if (pinned_) {
    cpu_set_t old;
    std::memcpy(&old, old_affinity_, std::min(sizeof old, sizeof old_affinity_));
    pthread_setaffinity_np(pthread_self(), sizeof old, &old);
  }
}

}  // namespace nnsmc
