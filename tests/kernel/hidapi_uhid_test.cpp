// The hidapi backend against a real kernel: virtual HID devices made through /dev/uhid (which
// the host kernel lacks) appear as hidraw nodes; hidapi must enumerate them with their ids,
// serial and usage, read their reports and descriptors, write output reports, and the
// connection must notice an unplug and reopen the device when it returns. Runs only in the
// QEMU guest (tests/kernel/run_vm.sh).
#include <gtest/gtest.h>

#include <unistd.h>

#include <thread>

#include "drivers/hid/hid_connection.h"
#include "drivers/hid/hidapi_backend.h"
#include "drivers/hid/uhid_device.h"
#include "drivers/hid/uhid_replay.h"
#include "drivers/hid6dof/hid6dof_driver.h"
#include "drivers/phantom/phantom_driver.h"
#include "firmware_iface/phantom_hid_report.h"
#include "firmware_iface/spacemouse_hid.h"

namespace pd::drivers {
namespace {

namespace ph = fw::phantom;
using namespace std::chrono_literals;

UhidIdentity bridge_identity() {
  return {"PD Phantom bridge", "PD-VM-0001", 0x05, ph::kVendorId, ph::kProductId};
}

std::unique_ptr<UhidDevice> make(const UhidIdentity& id, std::span<const uint8_t> descriptor) {
  auto d = UhidDevice::create(id, descriptor);
  EXPECT_TRUE(d) << d.error();
  if (!d) return nullptr;
  auto started = (*d)->wait_started(2000ms);
  EXPECT_TRUE(started && *started) << "the kernel did not bind the device";
  // devtmpfs makes the hidraw node on its own thread, late on a loaded emulated CPU: wait
  // until hidapi lists it and the node opens, rather than a fixed time.
  auto backend = HidapiBackend::create();
  EXPECT_TRUE(backend) << backend.error();
  if (!backend) return nullptr;
  bool ready = false;
  for (int i = 0; i < 300 && !ready; ++i) {
    if (auto list = (*backend)->enumerate())
      for (const auto& info : *list)
        if (info.vendor_id == id.vendor_id && info.product_id == id.product_id && info.serial == id.serial &&
            ::access(info.path.c_str(), R_OK | W_OK) == 0)
          ready = true;
    if (!ready) std::this_thread::sleep_for(10ms);
  }
  EXPECT_TRUE(ready) << "no hidraw node for " << id.name << " within 3 s";
  return std::move(*d);
}

std::vector<uint8_t> report(uint16_t seq, std::array<int32_t, 6> counts, uint8_t buttons = 0) {
  ph::InputReport r;
  r.sequence = seq;
  r.status = ph::kStatusHomed;
  r.buttons = buttons;
  r.counts = counts;
  const auto b = ph::encode_input(r);
  return {b.begin(), b.end()};
}

HidMatch bridge_ids() {
  HidMatch m;
  m.vendor_id = ph::kVendorId;
  m.product_id = ph::kProductId;
  return m;
}

TEST(HidapiOnUhid, EnumeratesReadsWritesAndReconnects) {
  auto bridge = make(bridge_identity(), ph::report_descriptor());
  ASSERT_TRUE(bridge);
  auto backend = HidapiBackend::create();
  ASSERT_TRUE(backend) << backend.error();
  auto list = (*backend)->enumerate();
  ASSERT_TRUE(list) << list.error();
  const HidDeviceInfo* found = nullptr;
  for (const auto& d : *list)
    if (d.vendor_id == ph::kVendorId && d.product_id == ph::kProductId) found = &d;
  ASSERT_NE(found, nullptr) << "hidapi does not list the bridge (" << list->size() << " devices)";
  EXPECT_EQ(found->serial, "PD-VM-0001");
  EXPECT_EQ(found->product, "PD Phantom bridge");
  EXPECT_EQ(found->usage_page, ph::kUsagePage);
  EXPECT_EQ(found->usage, ph::kUsageBridge);
  EXPECT_TRUE(found->path.starts_with("/dev/hidraw")) << found->path;

  SteadyClock clock;
  HidConnection connection(**backend, bridge_ids(), clock, 100ms);
  ASSERT_TRUE(connection.connect()) << connection.last_error();
  auto desc = connection.report_descriptor();
  ASSERT_TRUE(desc) << desc.error();
  EXPECT_EQ(*desc, ph::report_descriptor());   // read from sysfs

  PhantomCalibration cal;
  PhantomDriver driver(connection, clock, cal);
  ASSERT_TRUE(bridge->send_input(report(7, {100, 200, 300, 40, 50, 60}, ph::kInkwell)));
  ASSERT_TRUE(bridge->send_input(report(8, {300, 200, 300, 40, 50, 60})));
  std::vector<MasterState> got;
  for (int i = 0; i < 20 && got.size() < 2; ++i) {
    auto s = driver.read(100ms);
    ASSERT_TRUE(s) << s.error();
    if (*s) got.push_back(**s);
  }
  ASSERT_EQ(got.size(), 2u);
  EXPECT_TRUE(got[0].in_inkwell);
  EXPECT_TRUE(got[1].homed);
  EXPECT_NEAR(got[1].joints[0], 200 / ph::kActuatedCountsPerRad, 1e-9);   // relative to the inkwell
  EXPECT_EQ(driver.counters().sequence_gaps, 0u);

  // Output: through hidraw and the kernel to the device.
  ASSERT_TRUE(driver.set_force({1.5, -0.25, 9.0}, true));
  auto out = bridge->next_output(1000ms);
  ASSERT_TRUE(out && *out) << (out ? "no output report" : out.error());
  auto decoded = ph::decode_output(**out);
  ASSERT_TRUE(decoded) << decoded.error();
  EXPECT_EQ(decoded->force_milli, (std::array<int16_t, 3>{1500, -250, 3300}));
  EXPECT_TRUE(decoded->motors_enabled);

  // Unplug: the read fails once, naming the disconnection; then nothing until it returns.
  bridge.reset();
  bool saw_error = false;
  for (int i = 0; i < 10 && !saw_error; ++i) {
    auto s = driver.read(100ms);
    if (!s) {
      saw_error = true;
      EXPECT_NE(s.error().find("disconnected"), std::string::npos) << s.error();
    }
  }
  EXPECT_TRUE(saw_error);
  EXPECT_EQ(connection.state(), HidLinkState::disconnected);
  for (int i = 0; i < 3; ++i) {
    auto s = driver.read(50ms);
    ASSERT_TRUE(s) << s.error();
    EXPECT_FALSE(s->has_value());
  }

  // Back, under the same serial (its node may have another number): reopened, reading again.
  bridge = make(bridge_identity(), ph::report_descriptor());
  ASSERT_TRUE(bridge);
  std::optional<MasterState> after;
  for (int i = 0; i < 40 && !after; ++i) {
    ASSERT_TRUE(bridge->send_input(report(static_cast<uint16_t>(500 + i), {900, 200, 300, 40, 50, 60})));
    auto s = driver.read(50ms);
    ASSERT_TRUE(s) << s.error();
    if (*s) after = **s;
  }
  ASSERT_TRUE(after) << "no report after the device returned: " << connection.last_error();
  EXPECT_EQ(connection.state(), HidLinkState::connected);
  EXPECT_EQ(connection.epoch(), 2u);
  EXPECT_EQ(driver.counters().reconnects, 1u);
  EXPECT_EQ(driver.counters().sequence_gaps, 0u);
  EXPECT_TRUE(after->homed);   // the bridge kept power (homed bit set): the zeros still hold
}

TEST(HidapiOnUhid, ASpaceNavigatorDrivesTheSixDofMaster) {
  const auto d = fw::spacemouse::split_report_descriptor();
  auto mouse = make({"3Dconnexion SpaceNavigator", "", 0x05, fw::spacemouse::kLogitechVendorId, 0xC626}, d);
  ASSERT_TRUE(mouse);
  auto backend = HidapiBackend::create();
  ASSERT_TRUE(backend);
  SteadyClock clock;
  HidMatch m;
  m.vendor_id = fw::spacemouse::kLogitechVendorId;
  m.product_id = 0xC626;
  HidConnection connection(**backend, m, clock);
  ASSERT_TRUE(connection.connect()) << connection.last_error();
  auto driver = Hid6DofDriver::create(connection, clock, Hid6DofConfig::for_3dconnexion());
  ASSERT_TRUE(driver) << driver.error();
  // At rest first: a deflection already held when the device appears is not a command.
  ASSERT_TRUE(mouse->send_input(std::vector<uint8_t>{0x01, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00}));
  ASSERT_TRUE(mouse->send_input(std::vector<uint8_t>{0x01, 0x5E, 0x01, 0x00, 0x00, 0x00, 0x00}));   // X = +350
  ASSERT_TRUE(mouse->send_input(std::vector<uint8_t>{0x02, 0x00, 0x00, 0x00, 0x00, 0xA2, 0xFE}));   // Rz = -350
  ASSERT_TRUE(mouse->send_input(std::vector<uint8_t>{0x03, 0x01, 0x00}));                           // button 1
  std::optional<MasterState> last;
  for (int i = 0; i < 20; ++i) {
    auto s = (*driver)->read(100ms);
    ASSERT_TRUE(s) << s.error();
    if (*s) last = **s;
    if (last && last->clutch) break;
  }
  ASSERT_TRUE(last);
  EXPECT_NEAR(last->rate[0], 1.0, 1e-9);
  EXPECT_NEAR(last->rate[4], 1.0, 1e-9);   // wy = -Rz
  EXPECT_TRUE(last->clutch);
}

TEST(HidapiOnUhid, ARecordingPlaysBackAsTheRecordedDevice) {
  fw::hid::Recording rec;
  rec.vendor_id = fw::spacemouse::k3DconnexionVendorId;
  rec.product_id = 0xC635;
  rec.serial = "REC-1";
  rec.product = "SpaceMouse Compact";
  const auto d = fw::spacemouse::combined_report_descriptor();
  rec.descriptor.assign(d.begin(), d.end());
  for (int i = 0; i < 50; ++i)
    rec.reports.push_back({i * 2000, {0x01, static_cast<uint8_t>(i), 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0}});
  std::atomic<bool> stop{false};
  std::expected<uint64_t, std::string> played = 0;
  std::thread player([&] {
    SteadyClock c;
    UhidReplayOptions o;
    o.stop = &stop;
    played = play_on_uhid(rec, c, o);
  });
  auto backend = HidapiBackend::create();
  ASSERT_TRUE(backend);
  SteadyClock clock;
  HidMatch m;
  m.serial = "REC-1";
  HidConnection connection(**backend, m, clock, 20ms);
  for (int i = 0; i < 50 && !connection.connect(); ++i) std::this_thread::sleep_for(20ms);
  ASSERT_EQ(connection.state(), HidLinkState::connected) << connection.last_error();
  EXPECT_EQ(connection.device_info()->vendor_id, rec.vendor_id);
  EXPECT_EQ(connection.device_info()->product, "SpaceMouse Compact");
  EXPECT_EQ(*connection.report_descriptor(), rec.descriptor);
  std::vector<std::vector<uint8_t>> got;
  for (int i = 0; i < 200 && got.size() < rec.reports.size(); ++i) {
    auto r = connection.read(100ms);
    if (!r) break;
    if (*r) got.push_back(**r);
  }
  stop = true;
  player.join();
  ASSERT_TRUE(played) << played.error();
  EXPECT_EQ(*played, rec.reports.size());
  ASSERT_EQ(got.size(), rec.reports.size());
  for (size_t i = 0; i < got.size(); ++i) EXPECT_EQ(got[i], rec.reports[i].bytes) << "report " << i;
}

}  // namespace
}  // namespace pd::drivers
