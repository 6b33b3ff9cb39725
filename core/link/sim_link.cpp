#include "core/link/sim_link.h"

#include <algorithm>

namespace pd::link {

SimChannel::SimChannel(const Clock& clock, ChannelConfig config, uint64_t seed)
    : clock_(clock), config_(config), rng_(seed) {}

void SimChannel::send(msg::Envelope envelope) {
  const TimePoint now = clock_.now();
  envelope.set_schema_version(kSchemaVersion);
  envelope.set_send_time_ns(to_ns(now));
  envelope.set_sequence(++sequence_);
  std::string bytes = encode(envelope);
  ++counters_.sent;
  counters_.bytes += bytes.size();
  // Draw both numbers for every message so the random stream does not depend on outcomes.
  const double u_loss = std::uniform_real_distribution<double>(0.0, 1.0)(rng_);
  const double u_jitter = std::uniform_real_distribution<double>(0.0, 1.0)(rng_);
  if (u_loss < config_.loss) {
    ++counters_.lost;
    return;
  }
  const auto jitter = std::chrono::duration_cast<Duration>(config_.jitter * u_jitter);
  const TimePoint at = std::max(now + config_.latency + jitter, last_delivery_);
  last_delivery_ = at;
  queue_.push_back({at, std::move(bytes)});
}

std::vector<msg::Envelope> SimChannel::receive() {
  std::vector<msg::Envelope> out;
  errors_.clear();
  const TimePoint now = clock_.now();
  while (!queue_.empty() && queue_.front().deliver_at <= now) {
    auto e = decode(queue_.front().bytes);
    queue_.pop_front();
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
