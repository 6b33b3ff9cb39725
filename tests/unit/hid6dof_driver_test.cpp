#include <gtest/gtest.h>

#include "drivers/hid6dof/hid6dof_driver.h"
#include "firmware_iface/hid_descriptor.h"
#include "firmware_iface/spacemouse_hid.h"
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
  run(clock, **driver, 150);   // at rest after connecting: silent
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
  auto s = run(clock, **driver, 150);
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
  run(clock, **driver, 150);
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
  SimSpaceMouse mouse(clock, SpaceMouseLayout::split, [&](TimePoint) { return now; });
  mouse.truncate_every(3, 4);
  auto driver = Hid6DofDriver::create(mouse, clock, Hid6DofConfig::for_3dconnexion());
  ASSERT_TRUE(driver) << driver.error();
  run(clock, **driver, 150);
  now.axes = {200, 0, 0, 0, 0, 0};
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

// A device that plays reports at given times (ms since the start).
struct Played {
  SimClock clock;
  std::unique_ptr<mocks::SimRecordedDevice> device;
  std::unique_ptr<Hid6DofDriver> driver;
  Played(std::vector<uint8_t> descriptor, std::vector<std::pair<int, std::vector<uint8_t>>> reports) {
    std::vector<std::pair<int64_t, std::vector<uint8_t>>> us;
    for (auto& [ms, r] : reports) us.emplace_back(int64_t{ms} * 1000, std::move(r));
    device = std::make_unique<mocks::SimRecordedDevice>(clock, std::move(descriptor), drivers::HidDeviceInfo{}, std::move(us));
    auto d = Hid6DofDriver::create(*device, clock, Hid6DofConfig::for_3dconnexion());
    EXPECT_TRUE(d) << d.error();
    driver = std::move(*d);
  }
  // Every state up to `ms`, and the errors.
  std::vector<drivers::MasterState> until(int ms, std::vector<std::string>* errors = nullptr) {
    std::vector<drivers::MasterState> out;
    while (clock.now() - TimePoint{} < std::chrono::hours(1) + std::chrono::milliseconds(ms)) {
      clock.advance_to(clock.now() + std::chrono::milliseconds(1));
      for (;;) {
        auto s = driver->read(std::chrono::milliseconds(0));
        if (!s) {
          if (errors) errors->push_back(s.error());
          continue;
        }
        if (!*s) break;
        out.push_back(**s);
      }
    }
    return out;
  }
};

std::vector<uint8_t> split_descriptor() {
  const auto d = fw::spacemouse::split_report_descriptor();
  return {d.begin(), d.end()};
}
std::vector<uint8_t> translation(int16_t x, int16_t y = 0, int16_t z = 0) {
  auto u = [](int16_t v) { return static_cast<uint16_t>(v); };
  return {0x01, uint8_t(u(x)), uint8_t(u(x) >> 8), uint8_t(u(y)), uint8_t(u(y) >> 8), uint8_t(u(z)), uint8_t(u(z) >> 8)};
}

TEST(Hid6DofDriver, ADeflectionHeldAtConnectIsNoCommandUntilTheCapRests) {
  // Deflected from the moment it connects (reports every 8 ms), released at 300 ms, pushed at 400.
  std::vector<std::pair<int, std::vector<uint8_t>>> r;
  for (int t = 0; t < 300; t += 8) r.push_back({t, translation(300)});
  r.push_back({300, translation(0)});
  for (int t = 400; t < 500; t += 8) r.push_back({t, translation(300)});
  Played p(split_descriptor(), std::move(r));
  auto held = p.until(299);
  ASSERT_FALSE(held.empty());
  for (const auto& s : held) EXPECT_TRUE(s.rate.isZero());
  auto later = p.until(450);
  ASSERT_FALSE(later.empty());
  EXPECT_GT(later.back().rate[0], 0.8);
}

TEST(Hid6DofDriver, AnUnsignedStickAtRestReadsZero) {
  // Six 8-bit axes declared 0..255 (as many gamepads and joysticks do), no report ids.
  fw::hid::DescriptorWriter w;
  w.usage_page(fw::hid::page::kGenericDesktop).usage(fw::hid::gd::kJoystick).collection(fw::hid::CollectionType::application);
  w.usage_min(fw::hid::gd::kX).usage_max(fw::hid::gd::kRz).logical_min(0).logical_max(255).report_size(8).report_count(6);
  w.input(fw::hid::flag::kDataVarAbs).end_collection();
  Played p(w.bytes(), {{200, {128, 128, 128, 128, 128, 128}}, {300, {255, 128, 0, 128, 128, 128}}});
  auto rest = p.until(250);
  ASSERT_EQ(rest.size(), 1u);
  EXPECT_TRUE(rest[0].rate.isZero()) << rest[0].rate.transpose();
  auto moved = p.until(350);
  ASSERT_EQ(moved.size(), 1u);
  EXPECT_NEAR(moved[0].rate[0], 1.0, 1e-9);    // X full: vx
  EXPECT_NEAR(moved[0].rate[1], 1.0, 1e-9);    // Z at 0 (-1) with the -Z mapping: vy up
}

TEST(Hid6DofDriver, WhatCannotBeADeflectionIsRefusedNotClamped) {
  std::vector<std::string> errors;
  auto longer = translation(100);
  longer.push_back(0);
  Played p(split_descriptor(), {{200, translation(30000)},   // far outside -350..350
                                {210, longer},              // a byte too many
                                {220, translation(-400)},   // a small overshoot: taken, clamped
                                {230, translation(100)}});
  auto s = p.until(225, &errors);
  ASSERT_EQ(errors.size(), 2u);
  EXPECT_NE(errors[0].find("30000 is far outside the declared -350..350"), std::string::npos) << errors[0];
  EXPECT_NE(errors[1].find("8 bytes, its descriptor declares 7"), std::string::npos) << errors[1];
  ASSERT_EQ(s.size(), 1u);
  EXPECT_NEAR(s[0].rate[0], -1.0, 1e-9);
  EXPECT_EQ(p.driver->counters().bad_reports, 2u);
}

TEST(Hid6DofDriver, ANullStateValueIsNoDeflection) {
  fw::hid::DescriptorWriter w;
  w.usage_page(fw::hid::page::kGenericDesktop).usage(fw::hid::gd::kMultiAxisController).collection(fw::hid::CollectionType::application);
  w.usage_min(fw::hid::gd::kX).usage_max(fw::hid::gd::kRz).logical_min(-100).logical_max(100).report_size(8).report_count(6);
  w.input(fw::hid::flag::kDataVarAbs | fw::hid::flag::kNullState).end_collection();
  Played p(w.bytes(), {{200, {100, 0, 0, 0, 0, 0}}, {210, {0x80, 0, 0, 0, 0, 0}}});   // 0x80 = -128: null
  auto s = p.until(220);
  ASSERT_EQ(s.size(), 2u);
  EXPECT_NEAR(s[0].rate[0], 1.0, 1e-9);
  EXPECT_EQ(s[1].rate[0], 0.0);
  EXPECT_EQ(p.driver->counters().bad_reports, 0u);
}

TEST(Hid6DofDriver, AButtonReportDoesNotRefreshAStaleDeflection) {
  // Deflected at 200 ms; the "released" report is lost; a button report at 600 ms.
  Played p(split_descriptor(), {{200, translation(300)}, {600, {0x03, 0x02, 0x00}}});
  auto s = p.until(700);
  ASSERT_EQ(s.size(), 2u);
  EXPECT_GT(s[0].rate[0], 0.8);
  EXPECT_TRUE(s[1].button2);
  EXPECT_TRUE(s[1].rate.isZero());
  EXPECT_EQ(s[1].rate_time, s[0].rate_time);   // buttons do not make the axes fresh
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
