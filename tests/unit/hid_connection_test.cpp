#include <gtest/gtest.h>

#include "drivers/hid/hid_connection.h"
#include "firmware_iface/phantom_hid_report.h"
#include "mocks/hid/sim_spacemouse.h"
#include "mocks/phantom/sim_phantom_bridge.h"

namespace pd {
namespace {

using drivers::HidConnection;
using drivers::HidLinkState;

drivers::HidMatch bridge_ids() {
  drivers::HidMatch m;
  m.vendor_id = fw::phantom::kVendorId;
  m.product_id = fw::phantom::kProductId;
  return m;
}

TEST(HidConnection, FindsTheMatchingDeviceAmongOthers) {
  SimClock clock;
  mocks::SimSpaceMouse mouse(clock, mocks::SpaceMouseLayout::split, [](TimePoint) { return mocks::SpaceMouseSample{}; });
  mocks::SimPhantomBridge bridge(clock, [](TimePoint) { return mocks::HandSample{}; });
  mocks::SimHidBackend bus;
  bus.add(mouse);
  bus.add(bridge);
  HidConnection c(bus, bridge_ids(), clock);
  EXPECT_EQ(c.state(), HidLinkState::searching);
  ASSERT_TRUE(c.connect()) << c.last_error();
  EXPECT_EQ(c.state(), HidLinkState::connected);
  EXPECT_EQ(c.device_info()->serial, "PD-SIM-0001");
  EXPECT_EQ(*c.report_descriptor(), fw::phantom::report_descriptor());
  auto r = c.read(std::chrono::milliseconds(0));
  ASSERT_TRUE(r && *r);
  EXPECT_EQ((**r)[0], fw::phantom::kInputReportId);
}

TEST(HidConnection, AbsentDeviceIsNamedAndRetriedOnSchedule) {
  SimClock clock;
  mocks::SimHidBackend bus;
  HidConnection c(bus, bridge_ids(), clock, std::chrono::milliseconds(250));
  auto r = c.connect();
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().find("1209:0001"), std::string::npos) << r.error();
  EXPECT_NE(r.error().find("not present"), std::string::npos) << r.error();
  // Reads while absent return nothing and do not fail.
  auto none = c.read(std::chrono::milliseconds(0));
  ASSERT_TRUE(none);
  EXPECT_FALSE(none->has_value());
  EXPECT_FALSE(c.write(std::vector<uint8_t>{2, 0, 0, 0, 0, 0, 0, 0}));
  EXPECT_EQ(c.counters().writes_dropped, 1u);
}

TEST(HidConnection, UnplugIsReportedOnceAndTheSameDeviceIsReopened) {
  SimClock clock;
  mocks::SimPhantomBridge bridge(clock, [](TimePoint) { return mocks::HandSample{}; });
  mocks::SimHidBackend bus;
  bus.add(bridge);
  HidConnection c(bus, bridge_ids(), clock, std::chrono::milliseconds(250));
  ASSERT_TRUE(c.connect());
  EXPECT_EQ(c.epoch(), 1u);
  const TimePoint t0 = clock.now();
  bridge.unplug();
  auto e = c.read(std::chrono::milliseconds(0));
  ASSERT_FALSE(e);
  EXPECT_NE(e.error().find("disconnected"), std::string::npos) << e.error();
  EXPECT_EQ(c.state(), HidLinkState::disconnected);
  // Further reads are quiet while it is gone, and after it returns, until the retry is due.
  for (int k = 1; k < 250; ++k) {
    clock.advance_to(t0 + k * std::chrono::milliseconds(1));
    if (k == 100) bridge.plug(false);
    auto r = c.read(std::chrono::milliseconds(0));
    ASSERT_TRUE(r) << r.error();
    EXPECT_FALSE(r->has_value());
  }
  clock.advance_to(t0 + std::chrono::milliseconds(251));
  auto back = c.read(std::chrono::milliseconds(0));
  ASSERT_TRUE(back) << back.error();
  EXPECT_TRUE(back->has_value());
  EXPECT_EQ(c.state(), HidLinkState::connected);
  EXPECT_EQ(c.epoch(), 2u);
  EXPECT_EQ(c.counters().disconnects, 1u);
  EXPECT_EQ(c.counters().connects, 2u);
}

TEST(HidConnection, ADifferentDeviceUnderTheSameSerialIsNotTakenForTheOld) {
  SimClock clock;
  mocks::SimPhantomBridge bridge(clock, [](TimePoint) { return mocks::HandSample{}; }, {}, std::chrono::milliseconds(1),
                                 "X1");
  mocks::SimHidBackend bus;
  bus.add(bridge);
  drivers::HidMatch any;
  HidConnection c(bus, any, clock, std::chrono::milliseconds(10));
  ASSERT_TRUE(c.connect());
  bridge.unplug();
  EXPECT_FALSE(c.read(std::chrono::milliseconds(0)));
  // A SpaceMouse claiming the bridge's ids and serial appears instead.
  struct Impostor final : mocks::SimHidPeripheral {
    Impostor(const Clock& c, drivers::HidDeviceInfo i)
        : SimHidPeripheral(c, std::move(i), std::vector<uint8_t>(fw::spacemouse::combined_report_descriptor().begin(),
                                                                 fw::spacemouse::combined_report_descriptor().end())) {}
    void produce(TimePoint, std::deque<std::vector<uint8_t>>&) override {}
    std::expected<void, std::string> consume(std::span<const uint8_t>) override { return {}; }
  };
  drivers::HidDeviceInfo info = bridge.info();
  info.path = "sim:elsewhere";
  Impostor impostor(clock, info);
  bus.add(impostor);
  clock.advance_to(clock.now() + std::chrono::milliseconds(20));
  auto r = c.connect();
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().find("different report descriptor"), std::string::npos) << r.error();
  EXPECT_EQ(c.state(), HidLinkState::disconnected);
}

}  // namespace
}  // namespace pd
