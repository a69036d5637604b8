// A UDP relay for fault tests: sits between a ground station and a vehicle and drops,
// duplicates and reorders datagrams (each one frame) with given probabilities.
#pragma once

#include <atomic>
#include <memory>
#include <random>
#include <thread>
#include <vector>

#include "capsule/firmware_bridge/transport.h"

namespace capsule::firmware_bridge::testing {

struct Faults {
  double drop = 0;       // probability a datagram is lost
  double duplicate = 0;  // probability it is delivered twice
  double reorder = 0;    // probability it is held back behind the next one
};

class LossyRelay {
 public:
  // Listens on 127.0.0.1 (an OS-chosen port, front_port()) and relays to vehicle_port.
  LossyRelay(uint16_t vehicle_port, const Faults& faults, unsigned seed)
      : front_(UdpTransport::Listen("127.0.0.1", 0)),
        back_(UdpTransport::Connect("127.0.0.1", vehicle_port)),
        faults_(faults),
        rng_(seed) {
    thread_ = std::thread([this] { Run(); });
  }
  ~LossyRelay() {
    stop_ = true;
    thread_.join();
  }
  uint16_t front_port() const { return front_->local_port(); }
  uint64_t dropped() const { return dropped_; }
  uint64_t relayed() const { return relayed_; }

 private:
  struct Direction {
    Transport* to;
    std::vector<uint8_t> held;
  };
  void Pass(Direction& d, const uint8_t* data, size_t n) {
    std::uniform_real_distribution<double> u(0, 1);
    ++relayed_;
    if (u(rng_) < faults_.drop) {
      ++dropped_;
      return;
    }
    if (d.held.empty() && u(rng_) < faults_.reorder) {
      d.held.assign(data, data + n);
      return;
    }
    d.to->Send(data, n);
    if (u(rng_) < faults_.duplicate) d.to->Send(data, n);
    if (!d.held.empty()) {
      d.to->Send(d.held.data(), d.held.size());
      d.held.clear();
    }
  }
  void Run() {
    Direction up{back_.get(), {}}, down{front_.get(), {}};
    uint8_t buf[2048];
    // Bounded: stops when told, or after 10 minutes at most.
    const double end = MonotonicSeconds() + 600;
    while (!stop_ && MonotonicSeconds() < end) {
      bool any = false;
      if (size_t n = front_->Receive(buf, sizeof(buf), 0.0005)) {
        Pass(up, buf, n);
        any = true;
      }
      if (size_t n = back_->Receive(buf, sizeof(buf), any ? 0 : 0.0005)) Pass(down, buf, n);
    }
  }

  std::unique_ptr<UdpTransport> front_, back_;
  Faults faults_;
  std::mt19937 rng_;
  std::atomic<bool> stop_{false};
  std::atomic<uint64_t> dropped_{0}, relayed_{0};
  std::thread thread_;
};

}  // namespace capsule::firmware_bridge::testing
