#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "drivers/phantom/phantom_driver.h"
#include "firmware_iface/phantom_hid_report.h"
#include "mocks/phantom/sim_phantom_bridge.h"

namespace pd {
namespace {

TEST(PhantomDriver, HomesInTheInkwellAndReportsJointAngles) {
  SimClock clock;
  const TimePoint t0 = clock.now();
  const std::array<double, 6> pose{0.1, 0.3, 0.5, -0.2, 0.4, 1.0};
  mocks::SimPhantomBridge bridge(
      clock,
      [&](TimePoint t) {
        mocks::HandSample h;
        // Resting at all-zero angles for 5 ms, then moving to `pose` over 100 ms (10 rad/s at most).
        const double u = std::clamp(seconds(t - t0 - std::chrono::milliseconds(5)) / 0.1, 0.0, 1.0);
        h.in_inkwell = t - t0 < std::chrono::milliseconds(5);
        for (int j = 0; j < 6; ++j) h.joints[j] = u * pose[j];
        h.button2 = !h.in_inkwell;
        return h;
      },
      {12345, -999, 42, 7, -7, 300});
  drivers::PhantomDriver driver(bridge, clock);
  std::optional<drivers::MasterState> last;
  for (int k = 0; k < 120; ++k) {
    clock.advance_to(t0 + k * std::chrono::milliseconds(1));
    auto s = driver.read(std::chrono::milliseconds(0));
    ASSERT_TRUE(s) << s.error();
    if (*s) last = **s;
  }
  ASSERT_TRUE(last);
  EXPECT_TRUE(last->homed);
  EXPECT_TRUE(last->button2);
  EXPECT_FALSE(last->in_inkwell);
  for (int j = 0; j < 6; ++j) {
    const double res = 1.0 / (j < 3 ? fw::phantom::kActuatedCountsPerRad : fw::phantom::kGimbalCountsPerRad);
    EXPECT_NEAR(last->joints[j], pose[j], res) << "joint " << j;
  }
  EXPECT_EQ(driver.counters().reports, 120u);
  EXPECT_EQ(driver.counters().sequence_gaps, 0u);
}

TEST(PhantomDriver, CountsReportsLostBetweenReads) {
  SimClock clock;
  const TimePoint t0 = clock.now();
  mocks::SimPhantomBridge bridge(clock, [](TimePoint) { return mocks::HandSample{}; });
  drivers::PhantomDriver driver(bridge, clock);
  ASSERT_TRUE(driver.read(std::chrono::milliseconds(0)));
  // 100 reports fall due; the host's queue keeps the newest 64, so the next read sees a gap of 36.
  clock.advance_to(t0 + std::chrono::milliseconds(100));
  ASSERT_TRUE(driver.read(std::chrono::milliseconds(0)));
  EXPECT_EQ(driver.counters().sequence_gaps, 36u);
  for (int k = 0; k < 63; ++k) ASSERT_TRUE(driver.read(std::chrono::milliseconds(0)));
  EXPECT_EQ(driver.counters().reports, 65u);
  EXPECT_EQ(driver.counters().sequence_gaps, 36u);
}

// A device that hands out whatever bytes a test gives it.
class ScriptedHid final : public drivers::HidDevice {
 public:
  std::vector<std::vector<uint8_t>> reports;
  std::vector<std::vector<uint8_t>> written;
  std::expected<std::optional<std::vector<uint8_t>>, std::string> read(std::chrono::milliseconds) override {
    if (reports.empty()) return std::optional<std::vector<uint8_t>>{};
    auto r = reports.front();
    reports.erase(reports.begin());
    return std::optional<std::vector<uint8_t>>{r};
  }
  std::expected<void, std::string> write(std::span<const uint8_t> r) override {
    written.emplace_back(r.begin(), r.end());
    return {};
  }
  std::expected<std::vector<uint8_t>, std::string> report_descriptor() override {
    return fw::phantom::report_descriptor();
  }
  std::string name() const override { return "scripted"; }
};

TEST(PhantomDriver, TruncatedAndGarbageReportsAreCountedAndDropped) {
  SimClock clock;
  ScriptedHid hid;
  const auto good = fw::phantom::encode_input({});
  hid.reports.push_back(std::vector<uint8_t>(good.begin(), good.begin() + 10));
  hid.reports.push_back({0x99, 1, 2, 3});
  hid.reports.push_back(std::vector<uint8_t>(good.begin(), good.end()));
  drivers::PhantomDriver driver(hid, clock);
  auto a = driver.read(std::chrono::milliseconds(0));
  ASSERT_FALSE(a);
  EXPECT_NE(a.error().find("10 bytes, expected 29"), std::string::npos);
  EXPECT_FALSE(driver.read(std::chrono::milliseconds(0)));
  auto c = driver.read(std::chrono::milliseconds(0));
  ASSERT_TRUE(c);
  EXPECT_TRUE(c->has_value());
  EXPECT_EQ(driver.counters().bad_reports, 2u);
  EXPECT_EQ(driver.counters().reports, 1u);
}

TEST(PhantomDriver, ForceOutputIsClampedToTheDeviceLimit) {
  SimClock clock;
  mocks::SimPhantomBridge bridge(clock, [](TimePoint) { return mocks::HandSample{}; });
  drivers::PhantomDriver driver(bridge, clock);
  ASSERT_TRUE(driver.set_force({10.0, -1.5, NAN}, true));
  ASSERT_TRUE(bridge.last_output());
  EXPECT_EQ(bridge.last_output()->force_milli, (std::array<int16_t, 3>{3300, -1500, 0}));
  EXPECT_TRUE(bridge.last_output()->motors_enabled);
}

TEST(PhantomDriver, OnlyItsOwnHomingCountsAndFaultsAreFlagged) {
  SimClock clock;
  ScriptedHid hid;
  fw::phantom::InputReport r;
  r.status = fw::phantom::kStatusHomed;   // the bridge says homed, but this driver never saw the inkwell
  r.counts = {INT32_MAX, INT32_MIN, 0, 0, 0, 0};
  auto push = [&](const fw::phantom::InputReport& rep) {
    const auto b = fw::phantom::encode_input(rep);
    hid.reports.emplace_back(b.begin(), b.end());
  };
  push(r);
  r.sequence = 1;
  r.status = fw::phantom::kStatusEncoderFault;
  push(r);
  r.sequence = 1;   // repeated
  r.status = 0;
  push(r);
  drivers::PhantomDriver driver(hid, clock, {});
  auto a = driver.read(std::chrono::milliseconds(0));
  ASSERT_TRUE(a && *a);
  EXPECT_FALSE((*a)->homed);
  EXPECT_FALSE((*a)->device_fault);
  EXPECT_NEAR((*a)->joints[0], INT32_MAX / fw::phantom::kActuatedCountsPerRad, 1e-6);
  auto b = driver.read(std::chrono::milliseconds(0));
  ASSERT_TRUE(b && *b);
  EXPECT_TRUE((*b)->device_fault);
  ASSERT_TRUE(driver.read(std::chrono::milliseconds(0)));
  EXPECT_EQ(driver.counters().device_faults, 1u);
  EXPECT_EQ(driver.counters().out_of_order, 1u);
  EXPECT_EQ(driver.counters().sequence_gaps, 0u);
}

TEST(PhantomDriver, AHugeForceSaturatesInItsOwnDirection) {
  SimClock clock;
  mocks::SimPhantomBridge bridge(clock, [](TimePoint) { return mocks::HandSample{}; });
  drivers::PhantomDriver driver(bridge, clock);
  ASSERT_TRUE(driver.set_force({1e17, -1e17, 1e300}, true));
  EXPECT_EQ(bridge.last_output()->force_milli, (std::array<int16_t, 3>{3300, -3300, 3300}));
}

TEST(PhantomDriver, AJointThatMovesFasterThanAHandIsGarbageNotMotion) {
  SimClock clock;
  ScriptedHid hid;
  auto push = [&](uint16_t seq, int32_t c0) {
    fw::phantom::InputReport r;
    r.sequence = seq;
    r.counts = {c0, 0, 0, 0, 0, 0};
    const auto b = fw::phantom::encode_input(r);
    hid.reports.emplace_back(b.begin(), b.end());
  };
  push(0, 0);
  push(1, 100);        // 12.5 rad/s: a fast hand
  push(2, 8100);       // 1 rad in 1 ms: garbage
  push(3, 200);        // continuous with the last good one
  push(13, 2200);      // 0.25 rad over 11 reports' time, after 9 lost: 22.7 rad/s, plausible
  drivers::PhantomDriver driver(hid, clock);
  std::vector<std::expected<std::optional<drivers::MasterState>, std::string>> out;
  for (int i = 0; i < 5; ++i) out.push_back(driver.read(std::chrono::milliseconds(0)));
  EXPECT_TRUE(out[0] && out[1]);
  ASSERT_FALSE(out[2]);
  EXPECT_NE(out[2].error().find("joint 1 moved 1.000 rad in 1 report(s)"), std::string::npos) << out[2].error();
  ASSERT_TRUE(out[3] && *out[3]);
  EXPECT_EQ((*out[3])->lost_before, 1u);   // the dropped report counts as lost
  ASSERT_TRUE(out[4] && *out[4]);
  EXPECT_EQ(driver.counters().implausible_reports, 1u);
  EXPECT_EQ(driver.counters().reports, 4u);
  // Encoders that jump and stay: taken after a run of agreeing reports, as a discontinuity.
  for (uint16_t k = 0; k < drivers::PhantomDriver::kAcceptJumpAfter; ++k) push(static_cast<uint16_t>(14 + k), 500000);
  int errors = 0;
  std::optional<drivers::MasterState> taken;
  for (int k = 0; k < drivers::PhantomDriver::kAcceptJumpAfter; ++k) {
    auto s = driver.read(std::chrono::milliseconds(0));
    if (!s) ++errors;
    else if (*s && !taken) taken = **s;
  }
  EXPECT_EQ(errors, drivers::PhantomDriver::kAcceptJumpAfter - 1);
  ASSERT_TRUE(taken);
  EXPECT_EQ(taken->lost_before, UINT32_MAX);
}

}  // namespace
}  // namespace pd
