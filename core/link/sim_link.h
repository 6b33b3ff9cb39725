#pragma once
// The simulated network between the sites: serialized envelopes delivered after a delay,
// with jitter and loss, in order (as over one TCP-like stream; the model's updates as a
// second stream beside it). Deterministic per seed.
#include <cstdint>
#include <deque>
#include <expected>
#include <random>
#include <string>
#include <vector>

#include "core/link/codec.h"
#include "core/link/transport.h"
#include "drivers/clock.h"

namespace pd::link {

struct ChannelConfig {
  Duration latency{};
  Duration jitter{};      // extra delay drawn uniformly from [0, jitter]
  double loss = 0.0;      // probability that a message is lost
};

struct ChannelCounters {
  uint64_t sent = 0;
  uint64_t delivered = 0;
  uint64_t lost = 0;
  uint64_t bytes = 0;
  uint64_t rejected = 0;  // arrived but failed to decode
};

class SimChannel {
 public:
  SimChannel(const Clock& clock, ChannelConfig config, uint64_t seed);
  // Stamps the envelope with the send time, a sequence number and the schema version.
  void send(msg::Envelope envelope);
  // Every message whose delivery time has come, decoded, oldest first.
  std::vector<msg::Envelope> receive();
  // Decode failures of the last receive(), one line each (never silent).
  const std::vector<std::string>& errors() const { return errors_; }
  const ChannelCounters& counters() const { return counters_; }

 private:
  struct InFlight {
    TimePoint deliver_at;
    std::string bytes;
  };
  const Clock& clock_;
  ChannelConfig config_;
  std::mt19937_64 rng_, model_rng_;
  std::deque<InFlight> queue_;
  TimePoint last_delivery_{}, last_model_delivery_{};
  uint64_t sequence_ = 0;
  ChannelCounters counters_;
  std::vector<std::string> errors_;
};

struct LinkConfig {
  double round_trip_s = 0.3;
  double up_share = 0.5;      // operator -> remote share of the round trip
  double jitter_s = 0.0;
  double loss = 0.0;
};

// Both directions: up carries commands, down carries frames and arm state.
class SimLink {
 public:
  SimLink(const Clock& clock, const LinkConfig& config, uint64_t seed);
  Transport& operator_end() { return operator_end_; }
  Transport& remote_end() { return remote_end_; }
  SimChannel up;
  SimChannel down;

 private:
  struct End final : Transport {
    End(SimChannel& out, SimChannel& in) : out_(out), in_(in) {}
    void send(msg::Envelope e) override { out_.send(std::move(e)); }
    std::vector<msg::Envelope> receive() override { return in_.receive(); }
    SimChannel& out_;
    SimChannel& in_;
  };
  End operator_end_{up, down};
  End remote_end_{down, up};
};

}  // namespace pd::link
