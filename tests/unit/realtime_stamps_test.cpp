// The kernel's CLOCK_REALTIME receive stamps on the steady clock: a pre-emption between the
// clock reads must not land in the stamp, and stamps never go backwards or into the future.
#include <gtest/gtest.h>

#include <deque>

#include "drivers/realtime_stamps.h"

namespace pd::drivers {
namespace {

using namespace std::chrono_literals;

// Two clocks 1000 s apart (realtime = steady + 1000 s); each steady read advances the steady
// clock by `tick`, and a scripted read can stall (the thread pre-empted) before it returns.
struct FakeClocks {
  std::chrono::nanoseconds steady_ns{5s};
  std::chrono::nanoseconds tick{100ns};
  std::chrono::nanoseconds realtime_offset{1000s};
  std::deque<std::chrono::nanoseconds> stalls_before_realtime;   // one per realtime read, then none

  RealtimeToSteady converter() {
    return RealtimeToSteady([this] { return steady_read(); }, [this] { return realtime_read(); });
  }
  TimePoint steady_read() {
    steady_ns += tick;
    return TimePoint(std::chrono::duration_cast<Duration>(steady_ns));
  }
  std::chrono::nanoseconds realtime_read() {
    if (!stalls_before_realtime.empty()) {
      steady_ns += stalls_before_realtime.front();
      stalls_before_realtime.pop_front();
    }
    steady_ns += tick;
    return steady_ns + realtime_offset;
  }
  // A kernel stamp `age` ago.
  std::chrono::nanoseconds stamp(std::chrono::nanoseconds age) const { return steady_ns + realtime_offset - age; }
  TimePoint steady_at(std::chrono::nanoseconds realtime) const {
    return TimePoint(std::chrono::duration_cast<Duration>(realtime - realtime_offset));
  }
};

TEST(RealtimeToSteady, AStampMovesOntoTheSteadyClockExactlyEnough) {
  FakeClocks c;
  auto conv = c.converter();
  const auto stamp = c.stamp(300us);
  const TimePoint when = conv.convert(stamp);
  EXPECT_LE(std::chrono::abs(when - c.steady_at(stamp)), 1us);
  EXPECT_EQ(conv.clamped(), 0u);
}

// The old conversion read the two clocks one after the other; a pre-emption of 2 ms between
// them moved the frame 2 ms into the past, behind the frame before it.
TEST(RealtimeToSteady, APreemptionBetweenTheClockReadsDoesNotLandInTheStamp) {
  FakeClocks c;
  auto conv = c.converter();
  const auto first = c.stamp(10us);
  const TimePoint a = conv.convert(first);
  const auto second = c.stamp(5us);
  c.stalls_before_realtime = {2ms};   // only the first bracket of this conversion is wide
  const TimePoint b = conv.convert(second);
  EXPECT_LE(std::chrono::abs(b - c.steady_at(second)), 1us) << "a wide bracket is read again";
  EXPECT_GT(b, a);
  EXPECT_EQ(conv.clamped(), 0u);
}

TEST(RealtimeToSteady, StampsNeverGoBackwardsNorIntoTheFuture) {
  FakeClocks c;
  auto conv = c.converter();
  // Every bracket of this conversion is pre-empted: the error cannot be read away, but the
  // order holds.
  const TimePoint a = conv.convert(c.stamp(10us));
  c.stalls_before_realtime = {3ms, 3ms, 3ms, 3ms};
  const TimePoint b = conv.convert(c.stamp(9us));
  EXPECT_GE(b, a);
  // The realtime clock steps back by an hour (an operator's `date`): the stamp of a frame
  // received before the step would be in the future; it is taken as now instead.
  const auto before_step = c.stamp(1us);
  c.realtime_offset -= 3600s;
  const TimePoint d = conv.convert(before_step);
  EXPECT_LE(d, TimePoint(std::chrono::duration_cast<Duration>(c.steady_ns)));
  EXPECT_GE(d, b);
  EXPECT_GE(conv.clamped(), 1u);
  // And forward by an hour: stamps from before the step would be an hour old; the next frame
  // stamped after the step is right again and in order.
  c.realtime_offset += 7200s;
  const TimePoint e = conv.convert(c.stamp(2us));
  EXPECT_GE(e, d);
  EXPECT_LE(std::chrono::abs(e - c.steady_at(c.stamp(2us))), 10us);
}

TEST(RealtimeToSteady, TheRealClocksAgreeWithinTheBracket) {
  RealtimeToSteady conv;
  timespec t{};
  ::clock_gettime(CLOCK_REALTIME, &t);
  const auto before = Clock_t::now();
  const TimePoint when = conv.convert(std::chrono::seconds(t.tv_sec) + std::chrono::nanoseconds(t.tv_nsec));
  EXPECT_LE(when, Clock_t::now());
  EXPECT_LE(std::chrono::abs(when - before), 5ms);
}

}  // namespace
}  // namespace pd::drivers
