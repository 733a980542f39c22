// A loop's real-time session: the requests of a RealtimeRequest made for the calling thread on
// construction, and undone on destruction; the definitions are in src/cpp/realtime_session.cpp. The loop runner
// (loop_runner.hpp) and the plant server's real-time mode (plant_server.hpp) each hold one while they
// run. Twin of nnsmc_pin/realtime/realtime_session.py (the records).
#pragma once

#include "nnsmc/api.hpp"

#include "nnsmc/realtime/realtime_session_spec.hpp"

namespace nnsmc {

class NNSMC_API RealtimeSession {
 public:
  explicit RealtimeSession(const RealtimeRequest& request);
  ~RealtimeSession();  // the previous scheduler and affinity back; munlockall if it locked
  RealtimeSession(const RealtimeSession&) = delete;
  RealtimeSession& operator=(const RealtimeSession&) = delete;
  const RealtimeGrants& grants() const { return grants_; }

 private:
  RealtimeGrants grants_;
  bool scheduled_ = false, locked_ = false, pinned_ = false;
  int old_policy_ = 0, old_priority_ = 0;
  unsigned char old_affinity_[128] = {};  // a cpu_set_t
};

}  // namespace nnsmc
