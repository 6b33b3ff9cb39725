// libFuzzer target: arbitrary CAN frames against every puck frame decoder, the error-frame
// decoder, the traffic describer, and the WAM driver's cycle. Properties checked:
//  - what a decoder accepts re-encodes to the same bytes (nothing ignored or misread);
//  - a driver that receives only garbage (no complete, well-formed set of positions) sends
//    no torque computed from it: every torque frame is zero or the gravity hold at the last
//    good positions (the same frame each time), and it never crashes, whatever the garbage
//    claims to be.
// Built twice: puck_frame_fuzz (decoders only, fast) and, with PD_FUZZ_DRIVER=1,
// wam_driver_fuzz (each input also goes through a WAM brought up on the simulated bus).
// Input: 12 bytes a frame: id (2, little-endian), flags (bit 0 extended, 1 remote, 2 error),
// length, 8 data bytes.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <deque>
#include <memory>

#include "drivers/wam/wam_driver.h"
#include "firmware_iface/can_error.h"
#include "firmware_iface/puck_protocol.h"
#include "firmware_iface/puck_traffic.h"
#include "mocks/wam/sim_arm.h"

#ifndef PD_FUZZ_DRIVER
#define PD_FUZZ_DRIVER 0
#endif

namespace {

using namespace pd;
namespace puck = fw::puck;

void check(bool ok) {
  if (!ok) __builtin_trap();
}

fw::CanFrame frame_from(const uint8_t* p) {
  fw::CanFrame f;
  f.id = static_cast<uint32_t>(p[0]) | (static_cast<uint32_t>(p[1]) << 8);
  f.extended = p[2] & 1;
  f.remote = p[2] & 2;
  f.error = p[2] & 4;
  f.len = p[3];   // may be > 8: decoders must refuse it, not read past the data
  for (int i = 0; i < 8; ++i) f.data[i] = p[4 + i];
  if (f.extended) f.id |= static_cast<uint32_t>(p[3] & 0x1F) << 16;
  return f;
}

void decoders(const fw::CanFrame& f) {
  auto m = puck::describe(f);
  if (m) (void)puck::to_json(*m), (void)puck::to_text(*m);
  auto a = puck::decode_id(f);
  if (!a) return;
  check(puck::encode_id(*a) == f.id);
  if (auto s = puck::decode_set(f); s && f.len == 6) {
    const auto back = puck::encode_set(*a, s->property_id, s->value);
    check(back.len == 6 && std::equal(back.data.begin(), back.data.begin() + 6, f.data.begin()) == (f.data[1] == 0));
  }
  if (auto p = puck::decode_position(f); p && f.len == 3) {
    check(*p >= puck::kPositionMin && *p <= puck::kPositionMax);
    auto back = puck::encode_position(*a, *p);
    check(back && std::equal(back->data.begin(), back->data.begin() + 3, f.data.begin()));
  }
  if (auto t = puck::decode_packed_torques(f)) {
    for (int32_t v : t->torques) check(v >= -puck::kMaxPackedTorque - 1 && v <= puck::kMaxPackedTorque);
  }
  if (f.error)
    if (auto e = fw::decode_error_frame(f)) (void)fw::to_text(*e);
}

// The driver's bus: the simulated arm for bring-up, then nothing but the fuzzer's frames.
class FuzzBus final : public drivers::CanBus {
 public:
  explicit FuzzBus(mocks::SimCanBus& sim) : sim_(sim) {}
  std::deque<fw::CanFrame> garbage;
  bool fuzzing = false;
  std::optional<fw::CanFrame> hold;
  std::expected<void, std::string> send(const fw::CanFrame& f) override {
    if (!fuzzing) return sim_.send(f);
    if (auto t = puck::decode_packed_torques(f); t && puck::decode_id(f) && puck::decode_id(f)->group) {
      bool zero = true;
      for (int32_t v : t->torques) zero = zero && v == 0;
      if (!zero) {
        if (!hold) hold = f;
        check(f == *hold);   // anything else was computed from garbage
      }
    }
    return {};
  }
  std::expected<std::optional<fw::CanFrame>, std::string> receive(std::chrono::microseconds t) override {
    if (!fuzzing) return sim_.receive(t);
    if (garbage.empty()) return std::optional<fw::CanFrame>{};
    fw::CanFrame f = garbage.front();
    garbage.pop_front();
    return std::optional<fw::CanFrame>{f};
  }
  std::string name() const override { return "fuzz"; }
  std::optional<TimePoint> last_receive_time() const override { return std::nullopt; }
  drivers::CanBusCounters counters() const override { return {}; }

 private:
  mocks::SimCanBus& sim_;
};

// A frame that is a well-formed position reply from one of the WAM's pucks could be real:
// the driver must act on those, so they are left out of the garbage.
bool could_be_real_position(const fw::CanFrame& f) {
  auto a = puck::decode_id(f);
  return a && a->group && a->to == puck::kGroupPosition && a->from >= 1 && a->from <= 4 && puck::decode_position(f);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  std::deque<fw::CanFrame> frames;
  for (size_t i = 0; i + 12 <= size; i += 12) {
    const fw::CanFrame f = frame_from(data + i);
    decoders(f);
    if (!could_be_real_position(f)) frames.push_back(f);
  }
  // Compiled out of the decoders' target, which then links the wire formats alone.
  if constexpr (PD_FUZZ_DRIVER) {
    if (frames.empty()) return 0;
    SimClock clock;
    mocks::SimArm arm(mocks::SimArmSpec::wam4(), &clock, false);
    FuzzBus bus(arm.bus());
    auto config = drivers::WamConfig::wam4();
    config.wake_wait = std::chrono::milliseconds(10);   // a second of physics per input is slow
    drivers::WamDriver wam(bus, clock, config);
    if (!wam.configure() || !wam.activate()) std::abort();
    arm.safety()->shift_activate();
    clock.advance_to(clock.now() + std::chrono::milliseconds(2));
    if (!wam.cycle()) std::abort();
    bus.fuzzing = true;
    bus.garbage = std::move(frames);
    for (int k = 0; k < 12 && wam.state().lifecycle == drivers::ArmLifecycle::Active; ++k) {
      clock.advance_to(clock.now() + std::chrono::milliseconds(2));
      (void)wam.cycle();
    }
  }
  return 0;
}
