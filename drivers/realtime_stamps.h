#pragma once
// Kernel receive stamps (SO_TIMESTAMPNS: CLOCK_REALTIME) moved onto the steady clock that
// the drivers live on.
//
// The offset between the two clocks is read as steady, realtime, steady: a pre-emption
// between the reads widens that bracket, and a wide bracket is read again (a few times at
// most), so that the offset's error is bounded by the narrowest bracket, not by whatever the
// scheduler did. What comes out never goes backwards from one stamp to the next (the kernel
// stamps a socket's frames in the order it queues them) and is never later than the steady
// clock's now: a realtime step (NTP, an operator's `date`) shows as a clamped stamp, counted,
// never as a frame from the future or one that came before its predecessor.
#include <chrono>
#include <cstdint>
#include <functional>

#include <time.h>

#include "drivers/clock.h"

namespace pd::drivers {

class RealtimeToSteady {
 public:
  using SteadyReader = std::function<TimePoint()>;
  using RealtimeReader = std::function<std::chrono::nanoseconds()>;   // since the epoch

  RealtimeToSteady() : steady_([] { return Clock_t::now(); }), realtime_(&read_realtime) {}
  // Injectable clocks, for tests.
  RealtimeToSteady(SteadyReader steady, RealtimeReader realtime)
      : steady_(std::move(steady)), realtime_(std::move(realtime)) {}

  // A realtime stamp on the steady clock.
  TimePoint convert(std::chrono::nanoseconds realtime_stamp) {
    TimePoint s0{}, s1{};
    std::chrono::nanoseconds r{};
    Duration best_width = Duration::max();
    Duration offset{};   // steady - realtime, as a steady duration
    for (int attempt = 0; attempt < kMaxReads; ++attempt) {
      s0 = steady_();
      r = realtime_();
      s1 = steady_();
      const Duration width = s1 - s0;
      if (width < best_width) {
        best_width = width;
        const TimePoint middle = s0 + width / 2;
        offset = middle.time_since_epoch() - std::chrono::duration_cast<Duration>(r);
      }
      if (best_width <= kTightBracket) break;
    }
    TimePoint when{std::chrono::duration_cast<Duration>(realtime_stamp) + offset};
    if (when > s1) {   // from the future: the realtime clock stepped back since the stamp
      when = s1;
      ++clamped_;
    }
    if (have_last_ && when < last_) {   // before the frame before it: a step, or read noise
      when = last_;
      ++clamped_;
    }
    last_ = when;
    have_last_ = true;
    return when;
  }

  // Stamps moved to keep the order or to stay out of the future.
  uint64_t clamped() const { return clamped_; }

 private:
  static constexpr int kMaxReads = 4;
  static constexpr Duration kTightBracket = std::chrono::microseconds(20);

  static std::chrono::nanoseconds read_realtime() {
    timespec t{};
    ::clock_gettime(CLOCK_REALTIME, &t);
    return std::chrono::seconds(t.tv_sec) + std::chrono::nanoseconds(t.tv_nsec);
  }

  SteadyReader steady_;
  RealtimeReader realtime_;
  TimePoint last_{};
  bool have_last_ = false;
  uint64_t clamped_ = 0;
};

}  // namespace pd::drivers
