// Garbage on every wire: decoders refuse it with a reason, drivers count it and go on, and
// nothing moves because of it. Deterministic random inputs, bounded in count.
#include <gtest/gtest.h>

#include <deque>

#include <algorithm>
#include <random>

#include "core/link/codec.h"
#include "drivers/hid6dof/hid6dof_driver.h"
#include "drivers/phantom/phantom_driver.h"
#include "drivers/wam/wam_driver.h"
#include "firmware_iface/candump.h"
#include "firmware_iface/phantom_hid_report.h"
#include "firmware_iface/spacemouse_hid.h"
#include "firmware_iface/puck_protocol.h"
#include "mocks/wam/sim_arm.h"

namespace pd {
namespace {

fw::CanFrame random_frame(std::mt19937& rng) {
  fw::CanFrame f;
  f.id = rng() & 0x7FF;
  f.len = static_cast<uint8_t>(rng() % 9);
  for (auto& b : f.data) b = static_cast<uint8_t>(rng());
  return f;
}

// What a decoder accepts must be exactly what the encoder writes for the decoded value:
// anything else would mean some bytes were ignored or misread.
TEST(GarbageInput, PuckDecodersAcceptOnlyWhatTheEncodersWrite) {
  std::mt19937 rng(11);
  int sets = 0, positions = 0, torques = 0;
  for (int i = 0; i < 200000; ++i) {
    fw::CanFrame f = random_frame(rng);
    const auto a = fw::puck::decode_id(f);
    ASSERT_TRUE(a);
    if (auto s = fw::puck::decode_set(f); s && f.len == 6) {
      ++sets;
      fw::CanFrame g = fw::puck::encode_set(*a, s->property_id, s->value);
      f.data[1] = 0;   // the reserved byte is not part of the value
      g.data[6] = f.data[6], g.data[7] = f.data[7];
      EXPECT_EQ(g, f);
    }
    if (auto p = fw::puck::decode_position(f); p && f.len == 3) {
      ++positions;
      auto g = fw::puck::encode_position(*a, *p);
      ASSERT_TRUE(g);
      for (int k = 0; k < 3; ++k) EXPECT_EQ(g->data[k], f.data[k]);
    }
    if (auto t = fw::puck::decode_packed_torques(f)) {
      ++torques;
      if (std::find(t->torques.begin(), t->torques.end(), -8192) != t->torques.end()) continue;   // saturates
      const fw::CanFrame g = fw::puck::encode_packed_torques(*a, t->property_id, t->torques);
      for (int k = 0; k < 8; ++k) EXPECT_EQ(g.data[k], f.data[k]);
    }
  }
  EXPECT_GT(sets, 5000);
  EXPECT_GT(positions, 2000);
  EXPECT_GT(torques, 10000);
}

TEST(GarbageInput, CandumpParserRefusesMutatedLines) {
  std::mt19937 rng(12);
  const std::string good = "(1700000000.000100) can0 123#DEADBEEF";
  const std::string alphabet = "0123456789ABCDEFabcdefxR#(). -\n";
  int refused = 0;
  for (int i = 0; i < 50000; ++i) {
    std::string s = good;
    for (int k = 0, n = 1 + rng() % 4; k < n; ++k) {
      const size_t at = rng() % (s.size() + 1);
      switch (rng() % 3) {
        case 0: s.insert(at, 1, alphabet[rng() % alphabet.size()]); break;
        case 1: if (at < s.size()) s.erase(at, 1); break;
        default: if (at < s.size()) s[at] = alphabet[rng() % alphabet.size()]; break;
      }
    }
    auto l = fw::parse_candump(s);
    if (!l) {
      ++refused;
    } else {
      EXPECT_LE(l->frame.len, 8);
    }
  }
  EXPECT_GT(refused, 10000);
}

// A bus that slips random frames in among the pucks' real replies.
class NoisyBus final : public drivers::CanBus {
 public:
  explicit NoisyBus(mocks::SimCanBus& inner) : inner_(inner) {}
  std::expected<void, std::string> send(const fw::CanFrame& f) override { return inner_.send(f); }
  std::expected<std::optional<fw::CanFrame>, std::string> receive(std::chrono::microseconds t) override {
    if (rng_() % 3 == 0) {
      // Garbage from the pucks' ids, in every shape but a well-formed position reply.
      fw::CanFrame f = random_frame(rng_);
      if (f.len == 3) f.len = 5;
      return std::optional<fw::CanFrame>{f};
    }
    return inner_.receive(t);
  }
  std::string name() const override { return "noisy"; }
  std::optional<TimePoint> last_receive_time() const override { return inner_.last_receive_time(); }
  drivers::CanBusCounters counters() const override { return inner_.counters(); }

 private:
  mocks::SimCanBus& inner_;
  std::mt19937 rng_{13};
};

TEST(GarbageInput, TheWamDriverCountsStrayFramesAndKeepsControl) {
  SimClock clock;
  mocks::SimArm arm(mocks::SimArmSpec::carrier6({0.0, 0.0, 0.8, 0.0, 0.0, 0.0}));
  NoisyBus bus(arm.bus());
  drivers::WamDriver wam(bus, clock, drivers::WamConfig::carrier6());
  ASSERT_TRUE(wam.configure());
  ASSERT_TRUE(wam.activate());
  const TimePoint t0 = clock.now();
  drivers::ArmCommand hold{clock.now(), {0.0, 0.0, 0.8, 0.0, 0.0, 0.0}, {}, {}};
  for (int k = 1; k <= 2000; ++k) {
    clock.advance_to(t0 + k * std::chrono::milliseconds(1));
    arm.step(0.001);
    if (k % 2) continue;
    ASSERT_TRUE(wam.write(hold));
    auto s = wam.cycle();
    ASSERT_TRUE(s) << s.error();
  }
  EXPECT_GT(wam.counters().bad_frames, 500u);
  EXPECT_EQ(wam.state().lifecycle, drivers::ArmLifecycle::Active);
  for (int i = 0; i < 6; ++i) EXPECT_NEAR(arm.q()[i], hold.q[i], 2e-3);
}

class RandomHid final : public drivers::HidDevice {
 public:
  std::deque<std::vector<uint8_t>> first;   // handed out before the noise
  std::expected<std::optional<std::vector<uint8_t>>, std::string> read(std::chrono::milliseconds) override {
    if (!first.empty()) {
      auto f = std::move(first.front());
      first.pop_front();
      return std::optional<std::vector<uint8_t>>{std::move(f)};
    }
    std::vector<uint8_t> r(rng_() % 40);
    for (auto& b : r) b = static_cast<uint8_t>(rng_());
    if (!r.empty() && rng_() % 2) r[0] = fw::phantom::kInputReportId;
    return std::optional<std::vector<uint8_t>>{r};
  }
  std::expected<void, std::string> write(std::span<const uint8_t>) override { return {}; }
  std::expected<std::vector<uint8_t>, std::string> report_descriptor() override { return descriptor; }
  std::string name() const override { return "random"; }
  std::vector<uint8_t> descriptor = fw::phantom::report_descriptor();

 private:
  std::mt19937 rng_{14};
};

TEST(GarbageInput, ThePhantomDriverCountsBadReportsAndGarbageNeverMovesAJointFast) {
  SimClock clock;
  RandomHid hid;
  drivers::PhantomDriver driver(hid, clock);
  int errors = 0;
  std::optional<std::array<double, 6>> last;
  for (int i = 0; i < 20000; ++i) {
    auto s = driver.read(std::chrono::milliseconds(0));
    if (!s) {
      ++errors;
      continue;
    }
    if (!*s) continue;
    // Whatever is accepted is either continuous with the last accepted sample or flagged as
    // a new start (which re-anchors teleop): garbage never becomes a jump of the stylus.
    if (last && (**s).lost_before != UINT32_MAX) {
      for (int j = 0; j < 6; ++j) {
        ASSERT_LE(std::abs((**s).joints[j] - (*last)[j]),
                  drivers::PhantomDriver::kMaxJointSpeed * 1e-3 * ((**s).lost_before + 1.0) + 1e-9);
      }
    }
    last = (**s).joints;
  }
  EXPECT_EQ(static_cast<uint64_t>(errors), driver.counters().bad_reports);
  EXPECT_EQ(driver.counters().bad_reports + driver.counters().reports, 20000u);
  EXPECT_GT(driver.counters().implausible_reports, 0u);
}

TEST(GarbageInput, TheSixDofDriverCountsBadReportsAndGarbageIsNotADeflection) {
  SimClock clock;
  RandomHid hid;
  const auto d = fw::spacemouse::split_report_descriptor();
  hid.descriptor.assign(d.begin(), d.end());
  // The cap at rest first (armed), then noise.
  hid.first = {{0x01, 0, 0, 0, 0, 0, 0}, {0x02, 0, 0, 0, 0, 0, 0}};
  auto driver = drivers::Hid6DofDriver::create(hid, clock, drivers::Hid6DofConfig::for_3dconnexion());
  ASSERT_TRUE(driver) << driver.error();
  int errors = 0, moving = 0;
  for (int i = 0; i < 20000; ++i) {
    clock.advance_to(clock.now() + std::chrono::milliseconds(1));
    auto s = (*driver)->read(std::chrono::milliseconds(0));
    if (!s) ++errors;
    else if (*s && !(**s).rate.isZero()) ++moving;
  }
  EXPECT_EQ(static_cast<uint64_t>(errors), (*driver)->counters().bad_reports);
  EXPECT_EQ((*driver)->counters().bad_reports + (*driver)->counters().reports, 20000u);
  EXPECT_GT((*driver)->counters().bad_reports, 19000u);
  // Random bytes of exactly the right length with every axis within twice its range: rare.
  EXPECT_LT(moving, 20) << moving << " random reports became a deflection";
}

TEST(GarbageInput, LinkBytesThatAreNotAnEnvelopeAreRefused) {
  std::mt19937 rng(15);
  int refused = 0;
  for (int i = 0; i < 20000; ++i) {
    std::string bytes(rng() % 64, '\0');
    for (auto& c : bytes) c = static_cast<char>(rng());
    if (!link::decode(bytes)) ++refused;
  }
  // Nearly all random bytes fail to parse or carry the wrong schema version.
  EXPECT_GT(refused, 19000);
}

}  // namespace
}  // namespace pd
