#include "core/link/sim_link.h"

#include <algorithm>

namespace pd::link {

SimChannel::SimChannel(const Clock& clock, ChannelConfig config, uint64_t seed)
    : clock_(clock), config_(config), rng_(seed), model_rng_(seed ^ 0x6d6f64656c5f7374ull) {}

void SimChannel::send(msg::Envelope envelope) {
  const TimePoint now = clock_.now();
  envelope.set_schema_version(kSchemaVersion);
  envelope.set_send_time_ns(to_ns(now));
  envelope.set_sequence(++sequence_);
  std::string bytes = encode(envelope);
  ++counters_.sent;
  counters_.bytes += bytes.size();
  // The model's updates go as a stream of their own, with their own draws: how many there are
  // depends on what the mapping thread had finished, which the scheduler decides, and the
  // video and commands must not: a run's figures for them depend on its seed alone.
  const bool model = envelope.has_model_update() || envelope.has_model_resync();
  auto& rng = model ? model_rng_ : rng_;
  TimePoint& last = model ? last_model_delivery_ : last_delivery_;
  // Draw both numbers for every message so the random stream does not depend on outcomes.
  const double u_loss = std::uniform_real_distribution<double>(0.0, 1.0)(rng);
  const double u_jitter = std::uniform_real_distribution<double>(0.0, 1.0)(rng);
  if (u_loss < config_.loss) {
    ++counters_.lost;
    return;
  }
  const auto jitter = std::chrono::duration_cast<Duration>(config_.jitter * u_jitter);
  const TimePoint at = std::max(now + config_.latency + jitter, last);
  last = at;
  queue_.push_back({at, std::move(bytes)});
}

std::vector<msg::Envelope> SimChannel::receive() {
  std::vector<msg::Envelope> out;
  errors_.clear();
  const TimePoint now = clock_.now();
  // Each stream is in order; the two interleave by delivery time.
  std::vector<std::string> due;
  for (auto it = queue_.begin(); it != queue_.end();) {
    if (it->deliver_at <= now) {
      due.push_back(std::move(it->bytes));
      it = queue_.erase(it);
    } else {
      ++it;
    }
  }
  for (const auto& bytes : due) {
    auto e = decode(bytes);
    if (!e) {
      ++counters_.rejected;
      errors_.push_back(e.error());
      continue;
    }
    ++counters_.delivered;
    out.push_back(std::move(*e));
  }
  return out;
}

namespace {
ChannelConfig direction(const LinkConfig& c, double share) {
  return {from_seconds(c.round_trip_s * share), from_seconds(c.jitter_s), c.loss};
}
}  // namespace

SimLink::SimLink(const Clock& clock, const LinkConfig& config, uint64_t seed)
    : up(clock, direction(config, config.up_share), seed * 2 + 1),
      down(clock, direction(config, 1.0 - config.up_share), seed * 2 + 2) {}

}  // namespace pd::link
