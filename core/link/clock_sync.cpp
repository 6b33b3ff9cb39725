#include "core/link/clock_sync.h"

#include <algorithm>
#include <vector>

namespace pd::link {

bool ClockSync::add(const TimeExchange& e) {
  // Monotonic clocks count nanoseconds since boot: anything near the int64 range is garbage
  // (and would overflow the sums below).
  constexpr int64_t kLimit = int64_t{1} << 61;
  for (int64_t t : {e.t1_ns, e.t2_ns, e.t3_ns, e.t4_ns})
    if (t > kLimit || t < -kLimit) {
      ++refused_;
      return false;
    }
  if (e.t4_ns < e.t1_ns || e.t3_ns < e.t2_ns || e.round_trip_ns() < 0) {
    ++refused_;
    return false;
  }
  samples_.push_back(e);
  while (samples_.size() > 1 && samples_.front().t4_ns < e.t4_ns - window_ns_) samples_.pop_front();
  // Bounded whatever the rate: a few hundred exchanges say all there is to say.
  while (samples_.size() > 512) samples_.pop_front();
  return true;
}

std::optional<ClockEstimate> ClockSync::estimate() const {
  if (samples_.empty()) return std::nullopt;
  const auto best = std::min_element(samples_.begin(), samples_.end(), [](const auto& a, const auto& b) {
    return a.round_trip_ns() < b.round_trip_ns();
  });
  std::vector<int64_t> rtt;
  for (const auto& s : samples_) rtt.push_back(s.round_trip_ns());
  std::sort(rtt.begin(), rtt.end());
  auto at = [&](double q) { return rtt[static_cast<size_t>(q * (rtt.size() - 1) + 0.5)]; };
  ClockEstimate c;
  c.offset_ns = best->offset_ns();
  c.offset_bound_ns = (best->round_trip_ns() + 1) / 2;
  c.rtt_ns = at(0.5);
  c.rtt_min_ns = rtt.front();
  c.rtt_jitter_ns = (at(0.9) - at(0.1)) / 2;
  c.samples = samples_.size();
  return c;
}

std::optional<int64_t> ClockSync::to_local_ns(int64_t peer_ns) const {
  const auto e = estimate();
  if (!e) return std::nullopt;
  return peer_ns - e->offset_ns;
}

}  // namespace pd::link
