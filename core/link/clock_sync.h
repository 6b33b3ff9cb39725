#pragma once
// The offset between two sites' monotonic clocks, estimated NTP style from request/reply
// exchanges. Each exchange bounds the offset to within half its round trip; the exchange
// with the smallest round trip in a recent window gives the tightest bound, so that one is
// used (queueing behind a video frame only ever adds delay).
#include <cstdint>
#include <deque>
#include <optional>

namespace pd::link {

struct TimeExchange {
  int64_t t1_ns = 0;   // request sent (local clock)
  int64_t t2_ns = 0;   // request received (peer clock)
  int64_t t3_ns = 0;   // reply sent (peer clock)
  int64_t t4_ns = 0;   // reply received (local clock)
  int64_t round_trip_ns() const { return (t4_ns - t1_ns) - (t3_ns - t2_ns); }
  // peer clock - local clock, if both directions took equally long
  int64_t offset_ns() const { return ((t2_ns - t1_ns) + (t3_ns - t4_ns)) / 2; }
};

struct ClockEstimate {
  int64_t offset_ns = 0;        // peer clock - local clock
  int64_t offset_bound_ns = 0;  // the true offset is within this of offset_ns (half the best round trip)
  int64_t rtt_ns = 0;           // median round trip over the window (what messages see)
  int64_t rtt_min_ns = 0;
  int64_t rtt_jitter_ns = 0;    // spread of the round trip: (p90 - p10) / 2
  size_t samples = 0;
};

class ClockSync {
 public:
  // Exchanges older than `window_ns` (local clock) are forgotten: the clocks drift apart,
  // typically by tens of microseconds a second.
  explicit ClockSync(int64_t window_ns = 10'000'000'000) : window_ns_(window_ns) {}
  // Refuses an exchange whose times are not causal (a negative round trip or a reply before
  // its request); returns whether it was taken.
  bool add(const TimeExchange& e);
  std::optional<ClockEstimate> estimate() const;
  // A peer clock reading in the local clock.
  std::optional<int64_t> to_local_ns(int64_t peer_ns) const;
  void reset() { samples_.clear(); }
  uint64_t refused() const { return refused_; }

 private:
  int64_t window_ns_;
  std::deque<TimeExchange> samples_;
  uint64_t refused_ = 0;
};

}  // namespace pd::link
