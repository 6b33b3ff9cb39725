#include <gtest/gtest.h>

#include "drivers/hid6dof/hid6dof_driver.h"
#include "firmware_iface/hid_descriptor.h"
#include "mocks/hid/sim_spacemouse.h"

namespace pd {
namespace {

using drivers::Hid6DofConfig;
using drivers::Hid6DofDriver;
using mocks::SimSpaceMouse;
using mocks::SpaceMouseLayout;
using mocks::SpaceMouseSample;

// Reads everything due over `ms` milliseconds and returns the last state.
std::optional<drivers::MasterState> run(SimClock& clock, Hid6DofDriver& d, int ms) {
  std::optional<drivers::MasterState> last;
  const TimePoint t0 = clock.now();
  for (int k = 1; k <= ms; ++k) {
    clock.advance_to(t0 + k * std::chrono::milliseconds(1));
    for (;;) {
      auto s = d.read(std::chrono::milliseconds(0));
      EXPECT_TRUE(s) << s.error();
      if (!s || !*s) break;
      last = **s;
    }
  }
  return last;
}

class SpaceMouseLayouts : public ::testing::TestWithParam<SpaceMouseLayout> {};

TEST_P(SpaceMouseLayouts, DeflectionBecomesRateInTheMasterFrame) {
  SimClock clock;
  SpaceMouseSample now;
  SimSpaceMouse mouse(clock, GetParam(), [&](TimePoint) { return now; });
  auto driver = Hid6DofDriver::create(mouse, clock, Hid6DofConfig::for_3dconnexion());
  ASSERT_TRUE(driver) << driver.error();
  // Full right (+X), pushed halfway down (+Z), twisted a quarter (+Rz).
  now.axes = {350, 0, 175, 0, 0, 88};
  auto s = run(clock, **driver, 50);
  ASSERT_TRUE(s);
  EXPECT_EQ(s->control, drivers::MasterControl::rate);
  const double db = 0.08;
  EXPECT_NEAR(s->rate[0], 1.0, 1e-9);                                  // vx: right
  EXPECT_NEAR(s->rate[1], -(0.5 - db) / (1 - db), 1e-9);              // vy: down is -up
  EXPECT_NEAR(s->rate[2], 0.0, 1e-12);
  EXPECT_NEAR(s->rate[4], -(88.0 / 350 - db) / (1 - db), 1e-9);       // wy from -Rz
  EXPECT_NEAR(s->rate[3], 0.0, 1e-12);
  // Inside the dead-band nothing moves.
  now.axes = {20, -20, 25, 10, -27, 0};
  s = run(clock, **driver, 50);
  ASSERT_TRUE(s);
  EXPECT_TRUE(s->rate.isZero());
}

TEST_P(SpaceMouseLayouts, ButtonsAndTheClutch) {
  SimClock clock;
  SpaceMouseSample now;
  SimSpaceMouse mouse(clock, GetParam(), [&](TimePoint) { return now; });
  auto driver = Hid6DofDriver::create(mouse, clock, Hid6DofConfig::for_3dconnexion());
  ASSERT_TRUE(driver) << driver.error();
  now.buttons = 0b10;
  auto s = run(clock, **driver, 20);
  ASSERT_TRUE(s);
  EXPECT_TRUE(s->button2);
  EXPECT_FALSE(s->clutch);
  now.buttons = 0b01;
  now.axes = {100, 0, 0, 0, 0, 0};
  s = run(clock, **driver, 20);
  ASSERT_TRUE(s);
  EXPECT_TRUE(s->clutch);
  EXPECT_GT(s->rate[0], 0.0);   // the driver reports; holding still is teleop's job
}

INSTANTIATE_TEST_SUITE_P(Both, SpaceMouseLayouts, ::testing::Values(SpaceMouseLayout::split, SpaceMouseLayout::combined));

TEST(Hid6DofDriver, PerDeviceMappingAndSignFromConfig) {
  SimClock clock;
  SpaceMouseSample now;
  SimSpaceMouse mouse(clock, SpaceMouseLayout::combined, [&](TimePoint) { return now; });
  Hid6DofConfig c = Hid6DofConfig::for_3dconnexion();
  c.axes[0] = {fw::hid::gd::kY, -1.0, 0.5};   // vx from -Y at half gain
  c.dead_band = 0.0;
  auto driver = Hid6DofDriver::create(mouse, clock, c);
  ASSERT_TRUE(driver) << driver.error();
  now.axes = {0, 175, 0, 0, 0, 0};
  auto s = run(clock, **driver, 20);
  ASSERT_TRUE(s);
  EXPECT_NEAR(s->rate[0], -0.25, 1e-9);
  EXPECT_NEAR(s->rate[2], 0.5, 1e-9);   // vz still reads +Y
}

TEST(Hid6DofDriver, ADeviceWithoutSixAxesIsRefusedNamingWhatIsMissing) {
  // A mouse-like device: X and Y only.
  fw::hid::DescriptorWriter w;
  w.usage_page(fw::hid::page::kGenericDesktop).usage(fw::hid::gd::kMouse).collection(fw::hid::CollectionType::application);
  w.usage(fw::hid::gd::kX).usage(fw::hid::gd::kY).logical_min(-127).logical_max(127).report_size(8).report_count(2);
  w.input(fw::hid::flag::kDataVarAbs).end_collection();
  SimClock clock;
  mocks::SimRecordedDevice mouse(clock, w.bytes(), {}, {});
  auto d = Hid6DofDriver::create(mouse, clock, Hid6DofConfig::for_3dconnexion());
  ASSERT_FALSE(d);
  EXPECT_NE(d.error().find("declares no Generic Desktop Z, Rx, Ry, Rz"), std::string::npos) << d.error();
}

TEST(Hid6DofDriver, BadConfigIsRefusedByName) {
  SimClock clock;
  SimSpaceMouse mouse(clock, SpaceMouseLayout::split, [](TimePoint) { return SpaceMouseSample{}; });
  Hid6DofConfig c = Hid6DofConfig::for_3dconnexion();
  c.axes[2].sign = 2.0;
  auto d = Hid6DofDriver::create(mouse, clock, c);
  ASSERT_FALSE(d);
  EXPECT_NE(d.error().find("axis vz: sign 2"), std::string::npos) << d.error();
  c = Hid6DofConfig::for_3dconnexion();
  c.axes[5].source = 0x38;
  d = Hid6DofDriver::create(mouse, clock, c);
  ASSERT_FALSE(d);
  EXPECT_NE(d.error().find("axis wz: source usage 0x38"), std::string::npos) << d.error();
}

TEST(Hid6DofDriver, TruncatedAndGarbageReportsAreCountedAndNeverMoveAnAxis) {
  SimClock clock;
  SpaceMouseSample now;
  now.axes = {200, 0, 0, 0, 0, 0};
  SimSpaceMouse mouse(clock, SpaceMouseLayout::split, [&](TimePoint) { return now; });
  mouse.truncate_every(3, 4);
  auto driver = Hid6DofDriver::create(mouse, clock, Hid6DofConfig::for_3dconnexion());
  ASSERT_TRUE(driver) << driver.error();
  int errors = 0;
  const TimePoint t0 = clock.now();
  for (int k = 1; k <= 400; ++k) {
    clock.advance_to(t0 + k * std::chrono::milliseconds(1));
    for (;;) {
      auto s = (*driver)->read(std::chrono::milliseconds(0));
      if (!s) {
        ++errors;
        EXPECT_NE(s.error().find("bytes, its descriptor declares 7"), std::string::npos) << s.error();
        continue;
      }
      if (!*s) break;
      EXPECT_NEAR((**s).rate[0], (200.0 / 350 - 0.08) / 0.92, 1e-9);
    }
  }
  EXPECT_GT(errors, 10);
  EXPECT_EQ(static_cast<uint64_t>(errors), (*driver)->counters().bad_reports);
  EXPECT_EQ(mouse.fault_counters().truncated, (*driver)->counters().bad_reports);
}

TEST(Hid6DofDriver, HasNoForceOutput) {
  SimClock clock;
  SimSpaceMouse mouse(clock, SpaceMouseLayout::split, [](TimePoint) { return SpaceMouseSample{}; });
  auto d = Hid6DofDriver::create(mouse, clock, Hid6DofConfig::for_3dconnexion());
  ASSERT_TRUE(d);
  EXPECT_TRUE((*d)->set_force({0, 0, 0}, false));
  EXPECT_FALSE((*d)->set_force({0.5, 0, 0}, true));
}

}  // namespace
}  // namespace pd
