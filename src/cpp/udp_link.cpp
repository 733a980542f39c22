// The plant link over UDP on 127.0.0.1 (nnsmc/realtime/plant_link.hpp): two ports, non-blocking sockets,
// ppoll for the timeouts; a read drains what waits and keeps the newest frame.
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <string>
#include <thread>

#include "nnsmc/realtime/plant_link.hpp"

namespace nnsmc {

namespace {

std::string system_error(const char* what) { return std::string(what) + ": " + std::strerror(errno); }

class UdpSocket {
 public:
  UdpSocket(int own_port, int peer_port, const char* side) {
    for (int port : {own_port, peer_port})
      if (port < 1 || port > 65535)
        throw LinkError("udp: port " + std::to_string(port) + " is not in 1..65535; give e.g. udp:47000");
    fd_ = socket(AF_INET, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
    if (fd_ < 0) throw LinkError(system_error("udp: cannot open a socket"));
    sockaddr_in own{};
    own.sin_family = AF_INET;
    own.sin_port = htons(static_cast<std::uint16_t>(own_port));
    own.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    if (bind(fd_, reinterpret_cast<const sockaddr*>(&own), sizeof(own)) != 0) {
      const int error = errno;
      close(fd_);
      throw LinkError("udp: the " + std::string(side) + "'s port " + std::to_string(own_port) +
                      " on 127.0.0.1 cannot be bound (" + std::strerror(error) + "); " +
                      (error == EADDRINUSE ? "another process uses it: stop it or choose other ports"
                                           : "choose other ports"));
    }
    peer_.sin_family = AF_INET;
    peer_.sin_port = htons(static_cast<std::uint16_t>(peer_port));
    peer_.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  }
  ~UdpSocket() { close(fd_); }
  UdpSocket(const UdpSocket&) = delete;
  UdpSocket& operator=(const UdpSocket&) = delete;

  // One frame of Bytes bytes, encoded here, as one datagram.
  template <std::size_t Bytes, class Frame>
  bool send(const Frame& frame, LinkCounters& counters) noexcept {
    std::uint8_t bytes[Bytes];
    encode(frame, bytes);
    const ssize_t sent = sendto(fd_, bytes, Bytes, 0, reinterpret_cast<const sockaddr*>(&peer_), sizeof(peer_));
    if (sent == static_cast<ssize_t>(Bytes)) {
      ++counters.sent;
      return true;
    }
    ++counters.send_failures;  // a full buffer (EAGAIN), or no one on the peer's port yet (ECONNREFUSED)
    return false;
  }

  // Every datagram waiting, the newest accepted one kept: FRAME, REFUSED (only refused ones) or TIMEOUT.
  template <class Frame>
  LinkRead receive(Frame& frame, std::int64_t timeout_ns, LinkCounters& counters) noexcept {
    const std::int64_t deadline = timeout_ns > 0 ? monotonic_ns() + timeout_ns : 0;
    for (;;) {
      bool accepted = false, refused = false;
      for (;;) {
        std::uint8_t bytes[kSensorFrameBytes + 1];  // one byte more: an oversized datagram shows
        const ssize_t size = recv(fd_, bytes, sizeof(bytes), MSG_TRUNC);
        if (size < 0) {
          if (errno == EINTR) continue;
          break;  // EAGAIN: drained (ECONNREFUSED from an earlier send is dropped the same way)
        }
        if (decode(bytes, static_cast<std::size_t>(size), frame) == FrameCheck::OK) {
          accepted = true;
          ++counters.received;
        } else {
          refused = true;
          ++counters.refused;
        }
      }
      if (accepted) return LinkRead::FRAME;
      if (refused) return LinkRead::REFUSED;
      if (timeout_ns == 0) break;
      timespec wait{};
      if (timeout_ns > 0) {
        const std::int64_t remaining = deadline - monotonic_ns();
        if (remaining <= 0) break;
        wait = timespec{static_cast<time_t>(remaining / 1000000000), static_cast<long>(remaining % 1000000000)};
      }
      pollfd request{fd_, POLLIN, 0};
      ppoll(&request, 1, timeout_ns < 0 ? nullptr : &wait, nullptr);  // to the nanosecond, unlike poll
    }
    ++counters.timeouts;
    return LinkRead::TIMEOUT;
  }

 private:
  int fd_ = -1;
  sockaddr_in peer_{};
};

class UdpPlant final : public PlantEnd {
 public:
  UdpPlant(int plant_port, int controller_port) : socket_(plant_port, controller_port, "plant") {}
  LinkRead read_command(CommandFrame& f, std::int64_t timeout_ns) noexcept override {
    return socket_.receive(f, timeout_ns, counters_);
  }
  bool write_sensor(const SensorFrame& f) noexcept override {
    return socket_.send<kSensorFrameBytes>(f, counters_);
  }
  const LinkCounters& counters() const noexcept override { return counters_; }

 private:
  UdpSocket socket_;
  LinkCounters counters_;
};

class UdpController final : public ControllerEnd {
 public:
  UdpController(int plant_port, int controller_port) : socket_(controller_port, plant_port, "controller") {}
  LinkRead read_sensor(SensorFrame& f, std::int64_t timeout_ns) noexcept override {
    return socket_.receive(f, timeout_ns, counters_);
  }
  bool write_command(const CommandFrame& f) noexcept override {
    return socket_.send<kCommandFrameBytes>(f, counters_);
  }
  const LinkCounters& counters() const noexcept override { return counters_; }

 private:
  UdpSocket socket_;
  LinkCounters counters_;
};

}  // namespace

std::unique_ptr<PlantEnd> udp_plant(int plant_port, int controller_port) {
  return std::make_unique<UdpPlant>(plant_port, controller_port);
}
std::unique_ptr<ControllerEnd> udp_controller(int plant_port, int controller_port) {
  return std::make_unique<UdpController>(plant_port, controller_port);
}

}  // namespace nnsmc
