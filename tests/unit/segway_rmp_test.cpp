// Golden byte vectors for the Segway RMP CAN protocol. Each vector says where its bytes come
// from:
//  [orca-log] frames logged from a real RMP in tractor mode, standing still, in Orca's
//             src/components/segwayrmp/rmpdriver/can/CAN_Data_logged.txt (27/03/07); the
//             expected values computed by hand from the documented scale factors.
//  [libsegwayrmp] the byte layout libsegwayrmp's SegwayRMP::setOperationalMode etc. build.
//  [computed] bytes computed by hand (python, not this code) from the documented scale
//             factors (docs/segway-rmp.md): slots big-endian, 32-bit values low word first.
#include <gtest/gtest.h>

#include <cmath>

#include "tests/support/can_frames.h"

#include "firmware_iface/segway_rmp.h"

namespace pd::fw::rmp {
namespace {

constexpr auto frame = test::can_frame;
constexpr RmpModel kAllModels[] = {RmpModel::Rmp50, RmpModel::Rmp100, RmpModel::Rmp200, RmpModel::Rmp400};

template <typename T>
T status_as(const CanFrame& f, RmpModel m) {
  auto s = decode_status(f, m);
  EXPECT_TRUE(s) << (s ? "" : s.error());
  if (!s) return T{};
  EXPECT_TRUE(std::holds_alternative<T>(*s));
  return std::holds_alternative<T>(*s) ? std::get<T>(*s) : T{};
}

bool mentions(const std::string& error, const char* what) { return error.find(what) != std::string::npos; }

TEST(RmpScaleFactors, OneRowPerModelAsDocumented) {
  const ScaleFactors& small = scale_factors(RmpModel::Rmp50);
  EXPECT_DOUBLE_EQ(small.counts_per_m, 40181.0);
  EXPECT_DOUBLE_EQ(small.counts_per_m_per_s, 401.0);
  EXPECT_DOUBLE_EQ(small.counts_per_rev, 117031.0);
  EXPECT_DOUBLE_EQ(small.counts_per_nm, 1463.0);
  const ScaleFactors& big = scale_factors(RmpModel::Rmp200);
  EXPECT_DOUBLE_EQ(big.counts_per_m, 33215.0);
  EXPECT_DOUBLE_EQ(big.counts_per_m_per_s, 332.0);
  EXPECT_DOUBLE_EQ(big.counts_per_rev, 112644.0);
  EXPECT_DOUBLE_EQ(big.counts_per_nm, 1094.0);
  EXPECT_DOUBLE_EQ(scale_factors(RmpModel::Rmp100).counts_per_m, 40181.0);
  EXPECT_DOUBLE_EQ(scale_factors(RmpModel::Rmp400).counts_per_m, 33215.0);   // two RMP 200 bases
  for (RmpModel m : kAllModels) {
    EXPECT_DOUBLE_EQ(scale_factors(m).counts_per_deg, 7.8);
    EXPECT_DOUBLE_EQ(scale_factors(m).counts_per_deg_per_s, 7.8);
    EXPECT_DOUBLE_EQ(scale_factors(m).ui_battery_offset_v, 1.4);
    EXPECT_DOUBLE_EQ(scale_factors(m).ui_battery_v_per_count, 0.0125);
    EXPECT_DOUBLE_EQ(scale_factors(m).base_battery_counts_per_v, 4.0);
    EXPECT_DOUBLE_EQ(scale_factors(m).seconds_per_frame, 0.01);
    EXPECT_EQ(model_from_name(model_name(m)), m);
  }
  EXPECT_FALSE(model_from_name("rmp440"));
}

// [orca-log] "id:0401 00 07 00 02 00 02 00 08" and "id:0401 00 07 00 06 00 02 FF FA".
TEST(RmpStatusGolden, AttitudeFromTheLog) {
  auto a = status_as<RmpAttitude>(frame(0x401, {0x00, 0x07, 0x00, 0x02, 0x00, 0x02, 0x00, 0x08}), RmpModel::Rmp200);
  EXPECT_DOUBLE_EQ(a.pitch_deg, 7 / 7.8);
  EXPECT_DOUBLE_EQ(a.pitch_rate_deg_s, 2 / 7.8);
  EXPECT_DOUBLE_EQ(a.roll_deg, 2 / 7.8);
  EXPECT_DOUBLE_EQ(a.roll_rate_deg_s, 8 / 7.8);
  auto b = status_as<RmpAttitude>(frame(0x401, {0x00, 0x07, 0x00, 0x06, 0x00, 0x02, 0xFF, 0xFA}), RmpModel::Rmp50);
  EXPECT_DOUBLE_EQ(b.roll_rate_deg_s, -6 / 7.8);   // same for every model
}

// [computed] pitch -5 deg = -39 counts, pitch rate -10 deg/s = -78, roll 10 deg = 78, 180 deg = 1404.
TEST(RmpStatusGolden, AttitudeNegativeAndAtTheLimit) {
  const CanFrame f = frame(0x401, {0xFF, 0xD9, 0xFF, 0xB2, 0x00, 0x4E, 0x00, 0x00});
  EXPECT_EQ(*encode_status(RmpAttitude{-5.0, -10.0, 10.0, 0.0}, RmpModel::Rmp100), f);
  auto a = status_as<RmpAttitude>(f, RmpModel::Rmp100);
  EXPECT_DOUBLE_EQ(a.pitch_deg, -39 / 7.8);
  EXPECT_DOUBLE_EQ(a.pitch_rate_deg_s, -10.0);
  auto edge = status_as<RmpAttitude>(frame(0x401, {0x05, 0x7C, 0, 0, 0xFA, 0x84, 0, 0}), RmpModel::Rmp200);
  EXPECT_DOUBLE_EQ(edge.pitch_deg, 180.0);
  EXPECT_DOUBLE_EQ(edge.roll_deg, -180.0);
}

// [orca-log] "id:0402 00 00 00 00 FF E0 02 12": yaw rate -32 counts, frame 530 (the next 531).
TEST(RmpStatusGolden, WheelRatesFromTheLog) {
  auto r = status_as<RmpWheelRates>(frame(0x402, {0x00, 0x00, 0x00, 0x00, 0xFF, 0xE0, 0x02, 0x12}), RmpModel::Rmp200);
  EXPECT_DOUBLE_EQ(r.left_m_s, 0.0);
  EXPECT_DOUBLE_EQ(r.yaw_rate_deg_s, -32 / 7.8);
  EXPECT_EQ(r.frame_counter, 530);
}

// [computed] RMP 100: left -2 m/s = -802 counts (FCDE), right 0.25 m/s = 100.25 -> 100 (0064),
// yaw 5 deg/s = 39 (0027), frame 65535 (unsigned). RMP 200: 1 m/s = 332 (014C).
TEST(RmpStatusGolden, WheelRatesPerModel) {
  const CanFrame f = frame(0x402, {0xFC, 0xDE, 0x00, 0x64, 0x00, 0x27, 0xFF, 0xFF});
  EXPECT_EQ(*encode_status(RmpWheelRates{-2.0, 0.25, 5.0, 65535}, RmpModel::Rmp100), f);
  auto r = status_as<RmpWheelRates>(f, RmpModel::Rmp100);
  EXPECT_DOUBLE_EQ(r.left_m_s, -2.0);
  EXPECT_DOUBLE_EQ(r.right_m_s, 100 / 401.0);
  EXPECT_EQ(r.frame_counter, 65535);
  auto big = status_as<RmpWheelRates>(frame(0x402, {0x01, 0x4C, 0xFE, 0xB4, 0, 0, 0, 0}), RmpModel::Rmp200);
  EXPECT_DOUBLE_EQ(big.left_m_s, 1.0);
  EXPECT_DOUBLE_EQ(big.right_m_s, -1.0);
  auto small = status_as<RmpWheelRates>(frame(0x402, {0x01, 0x4C, 0xFE, 0xB4, 0, 0, 0, 0}), RmpModel::Rmp50);
  EXPECT_DOUBLE_EQ(small.left_m_s, 332 / 401.0);
}

// [orca-log] "id:0403 BF 8F FF FF 8F 09 FF FF": left 0xFFFFBF8F = -16497, right 0xFFFF8F09 = -28919
// counts, the low word first: a signed 32-bit count, negative.
TEST(RmpStatusGolden, WheelTravelFromTheLogIsSignedLowWordFirst) {
  const CanFrame f = frame(0x403, {0xBF, 0x8F, 0xFF, 0xFF, 0x8F, 0x09, 0xFF, 0xFF});
  auto big = status_as<RmpWheelTravel>(f, RmpModel::Rmp200);
  EXPECT_DOUBLE_EQ(big.left_m, -16497 / 33215.0);
  EXPECT_DOUBLE_EQ(big.right_m, -28919 / 33215.0);
  auto small = status_as<RmpWheelTravel>(f, RmpModel::Rmp50);
  EXPECT_DOUBLE_EQ(small.left_m, -16497 / 40181.0);
}

// [computed] RMP 100: +1 m = 40181 = 0x00009CF5 -> 9C F5 00 00; -1 m = 0xFFFF630B -> 63 0B FF FF.
TEST(RmpStatusGolden, WheelTravelPerModel) {
  const CanFrame f = frame(0x403, {0x9C, 0xF5, 0x00, 0x00, 0x63, 0x0B, 0xFF, 0xFF});
  EXPECT_EQ(*encode_status(RmpWheelTravel{1.0, -1.0}, RmpModel::Rmp100), f);
  EXPECT_EQ(*encode_status(RmpWheelTravel{1.0, -1.0}, RmpModel::Rmp50), f);
  EXPECT_NE(*encode_status(RmpWheelTravel{1.0, -1.0}, RmpModel::Rmp200), f);
}

// [orca-log] "id:0404 49 C2 00 00 09 9D 00 01": fore-aft 18882 counts, yaw 0x0001099D = 67997.
TEST(RmpStatusGolden, BodyTravelFromTheLog) {
  const CanFrame f = frame(0x404, {0x49, 0xC2, 0x00, 0x00, 0x09, 0x9D, 0x00, 0x01});
  auto big = status_as<RmpBodyTravel>(f, RmpModel::Rmp200);
  EXPECT_DOUBLE_EQ(big.fore_aft_m, 18882 / 33215.0);
  EXPECT_NEAR(big.yaw_deg, 217.31224, 1e-5);
  auto small = status_as<RmpBodyTravel>(f, RmpModel::Rmp100);
  EXPECT_NEAR(small.yaw_deg, 209.16612, 1e-5);
}

// [computed] RMP 100: fore-aft 2 m = 80362 (39 EA 00 01), yaw -90 deg = -29257.75 -> -29258
// (8D B6 FF FF). RMP 200: -1 m = -33215 (7E 41 FF FF), yaw 360 deg = 112644 (B8 04 00 01).
TEST(RmpStatusGolden, BodyTravelPerModelAndNegative) {
  EXPECT_EQ(*encode_status(RmpBodyTravel{2.0, -90.0}, RmpModel::Rmp100),
            frame(0x404, {0x39, 0xEA, 0x00, 0x01, 0x8D, 0xB6, 0xFF, 0xFF}));
  EXPECT_EQ(*encode_status(RmpBodyTravel{-1.0, 360.0}, RmpModel::Rmp200),
            frame(0x404, {0x7E, 0x41, 0xFF, 0xFF, 0xB8, 0x04, 0x00, 0x01}));
  auto b = status_as<RmpBodyTravel>(frame(0x404, {0x7E, 0x41, 0xFF, 0xFF, 0xB8, 0x04, 0x00, 0x01}), RmpModel::Rmp400);
  EXPECT_DOUBLE_EQ(b.fore_aft_m, -1.0);
  EXPECT_DOUBLE_EQ(b.yaw_deg, 360.0);
}

// [orca-log] "id:0405 FF D6 00 19 00 80 00 00": torques -42 and 25 counts; slot 2 (0x0080) is
// undocumented and kept. [computed] RMP 100: 1 N m = 1463 (05B7), -2 N m = -2926 (F492).
TEST(RmpStatusGolden, Torques) {
  const CanFrame logged = frame(0x405, {0xFF, 0xD6, 0x00, 0x19, 0x00, 0x80, 0x00, 0x00});
  auto t = status_as<RmpTorques>(logged, RmpModel::Rmp200);
  EXPECT_DOUBLE_EQ(t.left_nm, -42 / 1094.0);
  EXPECT_DOUBLE_EQ(t.right_nm, 25 / 1094.0);
  EXPECT_EQ(t.reserved[0], 0x0080);
  EXPECT_EQ(*encode_status(t, RmpModel::Rmp200), logged);
  EXPECT_EQ(*encode_status(RmpTorques{1.0, -2.0, {}}, RmpModel::Rmp100),
            frame(0x405, {0x05, 0xB7, 0xF4, 0x92, 0, 0, 0, 0}));
}

// [orca-log] "id:0406 00 01 00 00 01 8D 01 30": tractor, light, UI 1.4 + 397 * 0.0125 = 6.3625 V,
// base 304 / 4 = 76 V. [computed] balance, heavy, UI 7.4 V = 480 (01E0), base 72.5 V = 290 (0122).
TEST(RmpStatusGolden, PowerAndModes) {
  auto p = status_as<RmpPower>(frame(0x406, {0x00, 0x01, 0x00, 0x00, 0x01, 0x8D, 0x01, 0x30}), RmpModel::Rmp200);
  EXPECT_EQ(p.mode, OperationalMode::Tractor);
  EXPECT_EQ(p.gain, GainSchedule::Light);
  EXPECT_NEAR(p.ui_battery_v, 6.3625, 1e-12);
  EXPECT_DOUBLE_EQ(p.base_battery_v, 76.0);
  for (RmpModel m : kAllModels)
    EXPECT_EQ(*encode_status(RmpPower{OperationalMode::Balance, GainSchedule::Heavy, 7.4, 72.5}, m),
              frame(0x406, {0x00, 0x02, 0x00, 0x02, 0x01, 0xE0, 0x01, 0x22}));
}

// [orca-log] "id:0407 00 00 ..." and "id:0400 07 F0 05 04 0D 35 04 23" (build 2032; the other
// slots undocumented, kept). [computed] echo RMP 200: 0.5 m/s = 166 (00A6), -20 deg/s = -156 (FF64).
TEST(RmpStatusGolden, HeaderAndCommandEcho) {
  const CanFrame header = frame(0x400, {0x07, 0xF0, 0x05, 0x04, 0x0D, 0x35, 0x04, 0x23});
  auto h = status_as<RmpHeader>(header, RmpModel::Rmp200);
  EXPECT_EQ(h.build_id, 2032);
  EXPECT_EQ(h.reserved[2], 0x0423);
  EXPECT_EQ(*encode_status(h, RmpModel::Rmp200), header);
  auto zero = status_as<RmpCommandEcho>(frame(0x407, {0, 0, 0, 0, 0, 0, 0, 0}), RmpModel::Rmp200);
  EXPECT_DOUBLE_EQ(zero.velocity_m_s, 0.0);
  const CanFrame echo = frame(0x407, {0x00, 0xA6, 0xFF, 0x64, 0, 0, 0, 0});
  EXPECT_EQ(*encode_status(RmpCommandEcho{0.5, -20.0, {}}, RmpModel::Rmp200), echo);
  auto e = status_as<RmpCommandEcho>(echo, RmpModel::Rmp200);
  EXPECT_DOUBLE_EQ(e.velocity_m_s, 0.5);
  EXPECT_DOUBLE_EQ(e.yaw_rate_deg_s, -20.0);
}

// [orca-log] "id:0680 00 05 00 80 00 00 3E 57": word1 0x0080, motors enabled.
TEST(RmpStatusGolden, CuStatusWords) {
  auto c = status_as<RmpCuStatus>(frame(0x680, {0x00, 0x05, 0x00, 0x80, 0x00, 0x00, 0x3E, 0x57}), RmpModel::Rmp200);
  EXPECT_EQ(c.mode_and_wake, 5);
  EXPECT_EQ(c.word1, kWord1MotorsEnabled);
  EXPECT_EQ(c.word2, 0);
  EXPECT_EQ(word1_flags(c.word1), "motors enabled");
  EXPECT_EQ(word2_flags(kWord2EStopOpenA | kWord2EStopOpenB), "e-stop open (A); e-stop open (B)");
}

// [computed] RMP 200: 1 m/s = 332 (014C), -10 deg/s = -78 (FFB2). RMP 50: 1 m/s = 401 (0191),
// 10 deg/s = 78 (004E). Layout as CARMEN's segway_command and libsegwayrmp's move.
TEST(RmpCommandGolden, VelocityAndTurnPerModel) {
  EXPECT_EQ(*encode_command({1.0, -10.0}, RmpModel::Rmp200), frame(0x413, {0x01, 0x4C, 0xFF, 0xB2, 0, 0, 0, 0}));
  EXPECT_EQ(*encode_command({1.0, 10.0}, RmpModel::Rmp50), frame(0x413, {0x01, 0x91, 0x00, 0x4E, 0, 0, 0, 0}));
  EXPECT_EQ(*encode_command({-1.0, 0.0}, RmpModel::Rmp400), frame(0x413, {0xFE, 0xB4, 0, 0, 0, 0, 0, 0}));
  auto c = decode_command(frame(0x413, {0x01, 0x91, 0x00, 0x4E, 0, 0, 0, 0}), RmpModel::Rmp100);
  ASSERT_TRUE(c);
  EXPECT_DOUBLE_EQ(c->velocity_m_s, 1.0);
  EXPECT_DOUBLE_EQ(c->yaw_rate_deg_s, 10.0);
  EXPECT_EQ(c->config, ConfigCommand::None);
  EXPECT_EQ((*command_counts(frame(0x413, {0xFE, 0xB4, 0xFF, 0xB2, 0, 0, 0, 0}))), (std::array<int16_t, 2>{-332, -78}));
}

// [libsegwayrmp] setOperationalMode: data[5] = 0x10, data[7] = mode; setControllerGainSchedule
// data[5] = 0x0D; setBalanceModeLocking data[5] = 0x0F; resetAllIntegrators data[5] = 0x32.
// [computed] the others from the ids and arguments (Orca's ConfigurationCommand, CARMEN).
TEST(RmpCommandGolden, ConfigurationCommands) {
  struct Case {
    ConfigCommand c;
    uint16_t arg;
    std::array<uint8_t, 8> bytes;
  };
  const Case cases[] = {
      {ConfigCommand::MaxVelocityScale, 8, {0, 0, 0, 0, 0x00, 0x0A, 0x00, 0x08}},
      {ConfigCommand::MaxAccelerationScale, 16, {0, 0, 0, 0, 0x00, 0x0B, 0x00, 0x10}},
      {ConfigCommand::MaxTurnScale, 4, {0, 0, 0, 0, 0x00, 0x0C, 0x00, 0x04}},
      {ConfigCommand::GainSchedule, 1, {0, 0, 0, 0, 0x00, 0x0D, 0x00, 0x01}},
      {ConfigCommand::CurrentLimitScale, 256, {0, 0, 0, 0, 0x00, 0x0E, 0x01, 0x00}},
      {ConfigCommand::BalanceLockout, 1, {0, 0, 0, 0, 0x00, 0x0F, 0x00, 0x01}},
      {ConfigCommand::OperationalMode, 2, {0, 0, 0, 0, 0x00, 0x10, 0x00, 0x02}},
      {ConfigCommand::ResetIntegrators, kResetAll, {0, 0, 0, 0, 0x00, 0x32, 0x00, 0x0F}},
  };
  for (const Case& k : cases) {
    CanFrame f = frame(0x413, {});
    f.len = 8;
    f.data = k.bytes;
    EXPECT_EQ(*encode_command({0, 0, k.c, k.arg}, RmpModel::Rmp200), f) << config_name(k.c);
    auto d = decode_command(f, RmpModel::Rmp200);
    ASSERT_TRUE(d) << d.error();
    EXPECT_EQ(d->config, k.c);
    EXPECT_EQ(d->config_arg, k.arg);
  }
  EXPECT_EQ(scale_arg(ConfigCommand::MaxVelocityScale, 0.5), 8);
  EXPECT_EQ(scale_arg(ConfigCommand::MaxVelocityScale, 2.0), 16);
  EXPECT_EQ(scale_arg(ConfigCommand::CurrentLimitScale, 0.999), 255);
  EXPECT_EQ(scale_arg(ConfigCommand::CurrentLimitScale, -1.0), 0);
}

// [computed] 1176 counts is the velocity limit: 3.5422 m/s on an RMP 200, 2.9327 m/s on an RMP 50;
// 1024 counts of turn = 131.28 deg/s.
TEST(RmpCommandGolden, LimitsAreRefusedNotClamped) {
  EXPECT_EQ(*encode_command({1176 / 332.0, 1024 / 7.8}, RmpModel::Rmp200),
            frame(0x413, {0x04, 0x98, 0x04, 0x00, 0, 0, 0, 0}));
  EXPECT_EQ(*encode_command({-1176 / 401.0, -1024 / 7.8}, RmpModel::Rmp50),
            frame(0x413, {0xFB, 0x68, 0xFC, 0x00, 0, 0, 0, 0}));
  auto fast = encode_command({3.55, 0}, RmpModel::Rmp200);
  ASSERT_FALSE(fast);
  EXPECT_TRUE(mentions(fast.error(), "velocity")) << fast.error();
  EXPECT_TRUE(encode_command({3.55 * 332 / 401, 0}, RmpModel::Rmp200));   // fits the other model
  EXPECT_FALSE(encode_command({3.0, 0}, RmpModel::Rmp50));
  auto turn = encode_command({0, 132.0}, RmpModel::Rmp200);
  ASSERT_FALSE(turn);
  EXPECT_TRUE(mentions(turn.error(), "turn")) << turn.error();
  auto arg = encode_command({0, 0, ConfigCommand::MaxVelocityScale, 17}, RmpModel::Rmp200);
  ASSERT_FALSE(arg);
  EXPECT_TRUE(mentions(arg.error(), "max velocity scale argument 17")) << arg.error();
  EXPECT_FALSE(encode_command({std::nan(""), 0}, RmpModel::Rmp200));
}

// [computed] shutdown: id 0x412, 8 zero bytes (libsegwayrmp's zeroed Packet).
TEST(RmpShutdownGolden, IdAloneMatters) {
  EXPECT_EQ(encode_shutdown(), frame(0x412, {0, 0, 0, 0, 0, 0, 0, 0}));
  EXPECT_TRUE(decode_shutdown(encode_shutdown()));
  EXPECT_TRUE(decode_shutdown(frame(0x412, {0, 0, 0, 0, 0x01, 0x8E, 0, 0})));   // [orca-log] from the UI
  EXPECT_FALSE(decode_shutdown(frame(0x413, {0, 0, 0, 0, 0, 0, 0, 0})));
  CanFrame remote = frame(0x412, {});
  remote.remote = true;
  EXPECT_FALSE(decode_shutdown(remote));
}

TEST(RmpRoundTrip, EveryStatusMessageEveryModel) {
  const CanFrame frames[] = {
      frame(0x400, {0x07, 0xF0, 0x05, 0x04, 0x0D, 0x35, 0x04, 0x23}),
      frame(0x401, {0x00, 0x07, 0x00, 0x06, 0x00, 0x02, 0xFF, 0xFA}),
      frame(0x401, {0xFA, 0x84, 0x80, 0x00, 0x05, 0x7C, 0x7F, 0xFF}),
      frame(0x402, {0x80, 0x00, 0x7F, 0xFF, 0xFF, 0xE0, 0x02, 0x12}),
      frame(0x403, {0xBF, 0x8F, 0xFF, 0xFF, 0x8F, 0x09, 0xFF, 0xFF}),
      frame(0x403, {0x00, 0x00, 0x80, 0x00, 0xFF, 0xFF, 0x7F, 0xFF}),   // INT32_MIN, INT32_MAX
      frame(0x404, {0x49, 0xC2, 0x00, 0x00, 0x09, 0x9D, 0x00, 0x01}),
      frame(0x405, {0xFF, 0xD6, 0x00, 0x19, 0x00, 0x80, 0x00, 0x00}),
      frame(0x406, {0x00, 0x03, 0x00, 0x02, 0xFF, 0xFF, 0xFF, 0xFF}),
      frame(0x407, {0xFB, 0x68, 0x04, 0x00, 0x12, 0x34, 0x56, 0x78}),
      frame(0x680, {0x00, 0x05, 0x00, 0x80, 0x00, 0x00, 0x3E, 0x57}),
  };
  for (RmpModel m : kAllModels)
    for (const CanFrame& f : frames) {
      auto s = decode_status(f, m);
      ASSERT_TRUE(s) << model_name(m) << " 0x" << std::hex << f.id << ": " << s.error();
      auto back = encode_status(*s, m);
      ASSERT_TRUE(back) << back.error();
      EXPECT_EQ(*back, f) << model_name(m) << " 0x" << std::hex << f.id;
    }
}

TEST(RmpRoundTrip, ValuesComeBackWithinHalfACount) {
  for (RmpModel m : kAllModels) {
    const ScaleFactors& s = scale_factors(m);
    const RmpWheelTravel w{12.345678, -0.000123};
    const auto wb = std::get<RmpWheelTravel>(*decode_status(*encode_status(w, m), m));
    EXPECT_NEAR(wb.left_m, w.left_m, 0.5 / s.counts_per_m);
    EXPECT_NEAR(wb.right_m, w.right_m, 0.5 / s.counts_per_m);
    const RmpCommand c{-0.777, 33.3, ConfigCommand::ResetIntegrators, kResetYaw | kResetForeAft};
    const auto cb = *decode_command(*encode_command(c, m), m);
    EXPECT_NEAR(cb.velocity_m_s, c.velocity_m_s, 0.5 / s.counts_per_m_per_s);
    EXPECT_NEAR(cb.yaw_rate_deg_s, c.yaw_rate_deg_s, 0.5 / s.counts_per_deg_per_s);
    EXPECT_EQ(cb.config_arg, kResetYaw | kResetForeAft);
  }
}

TEST(RmpStatusAggregate, ACycleFillsEveryPart) {
  RmpStatus st;
  for (uint32_t id = 0x401; id <= 0x407; ++id) {
    EXPECT_FALSE(st.complete());
    auto s = decode_status(frame(id, {0, 1, 0, 1, 0, 0, 0, 0}), RmpModel::Rmp200);
    ASSERT_TRUE(s) << s.error();
    record(st, *s);
  }
  EXPECT_TRUE(st.complete());
  EXPECT_DOUBLE_EQ(st.attitude.pitch_deg, 1 / 7.8);
  EXPECT_EQ(st.power.mode, OperationalMode::Tractor);
  record(st, *decode_status(frame(0x680, {0, 0, 0, 0x80, 0, 0, 0, 0}), RmpModel::Rmp200));
  EXPECT_EQ(st.seen, 0x1FE);
  EXPECT_EQ(st.cu.word1, kWord1MotorsEnabled);
}

TEST(RmpBadFrames, EachRefusedWithItsReason) {
  auto wrong_id = decode_status(frame(0x408, {0, 0, 0, 0, 0, 0, 0, 0}), RmpModel::Rmp200);
  ASSERT_FALSE(wrong_id);
  EXPECT_TRUE(mentions(wrong_id.error(), "0x408")) << wrong_id.error();
  EXPECT_TRUE(mentions(wrong_id.error(), "not an RMP status id")) << wrong_id.error();

  auto short_frame = decode_status(frame(0x401, {0, 7, 0, 2, 0, 2, 0}), RmpModel::Rmp200);
  ASSERT_FALSE(short_frame);
  EXPECT_TRUE(mentions(short_frame.error(), "8 bytes, got 7")) << short_frame.error();

  CanFrame ext = frame(0x401, {0, 0, 0, 0, 0, 0, 0, 0});
  ext.extended = true;
  EXPECT_TRUE(mentions(decode_status(ext, RmpModel::Rmp200).error(), "extended"));
  CanFrame rtr = frame(0x401, {});
  rtr.remote = true;
  rtr.len = 8;
  EXPECT_TRUE(mentions(decode_status(rtr, RmpModel::Rmp200).error(), "remote"));
  CanFrame err = frame(0x401, {0, 0, 0, 0, 0, 0, 0, 0});
  err.error = true;
  EXPECT_TRUE(mentions(decode_status(err, RmpModel::Rmp200).error(), "error frame"));

  // 0x5A5A is what Orca's driver reads in a dropped packet: 2965 deg of pitch.
  auto pitch = decode_status(frame(0x401, {0x5A, 0x5A, 0, 0, 0, 0, 0, 0}), RmpModel::Rmp200);
  ASSERT_FALSE(pitch);
  EXPECT_TRUE(mentions(pitch.error(), "pitch 23130 counts")) << pitch.error();
  auto roll = decode_status(frame(0x401, {0, 0, 0, 0, 0xFA, 0x83, 0, 0}), RmpModel::Rmp200);   // -1405
  ASSERT_FALSE(roll);
  EXPECT_TRUE(mentions(roll.error(), "roll")) << roll.error();

  auto mode = decode_status(frame(0x406, {0, 4, 0, 0, 0, 0, 0, 0}), RmpModel::Rmp200);
  ASSERT_FALSE(mode);
  EXPECT_TRUE(mentions(mode.error(), "operational mode 4 out of range")) << mode.error();
  auto gain = decode_status(frame(0x406, {0, 1, 0, 3, 0, 0, 0, 0}), RmpModel::Rmp200);
  ASSERT_FALSE(gain);
  EXPECT_TRUE(mentions(gain.error(), "gain schedule 3 out of range")) << gain.error();
  auto echo = decode_status(frame(0x407, {0x04, 0x99, 0, 0, 0, 0, 0, 0}), RmpModel::Rmp200);   // 1177
  ASSERT_FALSE(echo);
  EXPECT_TRUE(mentions(echo.error(), "velocity 1177 counts out of range")) << echo.error();

  auto turn = decode_command(frame(0x413, {0, 0, 0x04, 0x01, 0, 0, 0, 0}), RmpModel::Rmp200);   // 1025
  ASSERT_FALSE(turn);
  EXPECT_TRUE(mentions(turn.error(), "turn 1025 counts out of range")) << turn.error();
  auto config = decode_command(frame(0x413, {0, 0, 0, 0, 0, 17, 0, 0}), RmpModel::Rmp200);
  ASSERT_FALSE(config);
  EXPECT_TRUE(mentions(config.error(), "configuration command 17 unknown")) << config.error();
  auto arg = decode_command(frame(0x413, {0, 0, 0, 0, 0, 50, 0, 0x10}), RmpModel::Rmp200);
  ASSERT_FALSE(arg);
  EXPECT_TRUE(mentions(arg.error(), "reset integrators argument 16 out of range")) << arg.error();
  auto not_cmd = decode_command(frame(0x412, {0, 0, 0, 0, 0, 0, 0, 0}), RmpModel::Rmp200);
  ASSERT_FALSE(not_cmd);
  EXPECT_TRUE(mentions(not_cmd.error(), "not the RMP command id")) << not_cmd.error();
  EXPECT_FALSE(decode_command(frame(0x413, {0, 0, 0, 0}), RmpModel::Rmp200));
  EXPECT_FALSE(decode_status(frame(0x413, {0, 0, 0, 0, 0, 0, 0, 0}), RmpModel::Rmp200));
}

TEST(RmpEncodeErrors, ValuesThatDoNotFitAreRefused) {
  auto pitch = encode_status(RmpAttitude{181.0, 0, 0, 0}, RmpModel::Rmp200);
  ASSERT_FALSE(pitch);
  EXPECT_TRUE(mentions(pitch.error(), "pitch")) << pitch.error();
  EXPECT_FALSE(encode_status(RmpWheelRates{100.0, 0, 0, 0}, RmpModel::Rmp200));   // 33200 counts
  EXPECT_FALSE(encode_status(RmpWheelTravel{70000.0, 0}, RmpModel::Rmp200));      // past 2^31 counts
  EXPECT_FALSE(encode_status(RmpPower{OperationalMode::Tractor, GainSchedule::Light, 1.0, 72.0}, RmpModel::Rmp200));
  EXPECT_FALSE(encode_status(RmpCommandEcho{4.0, 0, {}}, RmpModel::Rmp200));
}

}  // namespace
}  // namespace pd::fw::rmp
