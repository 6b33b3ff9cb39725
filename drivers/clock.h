#pragma once
// Time is steady_clock everywhere. Simulated runs inject a SimClock so tests are
// deterministic and can run faster than real time.
#include <chrono>
#include <thread>

namespace pd {

using Clock_t = std::chrono::steady_clock;
using TimePoint = Clock_t::time_point;
using Duration = Clock_t::duration;

inline double seconds(Duration d) { return std::chrono::duration<double>(d).count(); }
inline Duration from_seconds(double s) {
  return std::chrono::duration_cast<Duration>(std::chrono::duration<double>(s));
}

class Clock {
 public:
  virtual ~Clock() = default;
  virtual TimePoint now() const = 0;
  virtual void sleep_until(TimePoint t) = 0;
  void sleep_for(Duration d) { sleep_until(now() + d); }
};

class SteadyClock final : public Clock {
 public:
  TimePoint now() const override { return Clock_t::now(); }
  void sleep_until(TimePoint t) override { std::this_thread::sleep_until(t); }
};

// The steady clock shifted by a fixed amount: a site whose clock disagrees with the other's
// (the two sites' clocks are never synchronised; tests and `--clock-offset` inject this).
class OffsetClock final : public Clock {
 public:
  explicit OffsetClock(Duration offset) : offset_(offset) {}
  TimePoint now() const override { return Clock_t::now() + offset_; }
  void sleep_until(TimePoint t) override { std::this_thread::sleep_until(t - offset_); }

 private:
  Duration offset_;
};

// Advanced only by its owner; sleeping jumps ahead (single-threaded simulation).
class SimClock final : public Clock {
 public:
  explicit SimClock(TimePoint start = TimePoint{} + std::chrono::hours(1)) : now_(start) {}
  TimePoint now() const override { return now_; }
  void sleep_until(TimePoint t) override { if (t > now_) now_ = t; }
  void advance_to(TimePoint t) { if (t > now_) now_ = t; }

 private:
  TimePoint now_;
};

}  // namespace pd
