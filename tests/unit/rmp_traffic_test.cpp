// The Segway RMP's frames as pd-diag shows them. The logged frames are Orca's
// CAN_Data_logged.txt (a real RMP standing in tractor mode); the others computed from the
// documented scale factors (see segway_rmp_test.cpp).
#include <gtest/gtest.h>

#include "firmware_iface/candump.h"
#include "firmware_iface/rmp_traffic.h"

namespace pd::fw::rmp {
namespace {

std::expected<RmpMessage, std::string> message(const char* candump, RmpModel model = RmpModel::Rmp200) {
  auto l = parse_candump(candump);
  EXPECT_TRUE(l) << candump;
  if (!l) return std::unexpected(l.error());
  return describe(l->frame, model);
}

std::string text(const char* candump, RmpModel model = RmpModel::Rmp200) {
  auto m = message(candump, model);
  EXPECT_TRUE(m) << candump << ": " << (m ? "" : m.error());
  return m ? to_text(*m) : "";
}

TEST(RmpTraffic, DescribesEveryMessageInSiUnits) {
  EXPECT_EQ(text("(0.000000) can1 400#07F005040D350423"), "RMP -> host: header: build 2032");
  EXPECT_EQ(text("(0.000000) can1 401#0007000200020008"),
            "RMP -> host: attitude: pitch 0.897 deg, pitch rate 0.256 deg/s, roll 0.256 deg, roll rate 1.026 deg/s");
  EXPECT_EQ(text("(0.000000) can1 402#00000000FFE00212"),
            "RMP -> host: wheel rates: left 0.000 m/s, right 0.000 m/s, yaw rate -4.103 deg/s, frame 530");
  EXPECT_EQ(text("(0.000000) can1 403#BF8FFFFF8F09FFFF"), "RMP -> host: wheel travel: left -0.4967 m, right -0.8707 m");
  EXPECT_EQ(text("(0.000000) can1 404#49C20000099D0001"), "RMP -> host: body travel: fore-aft 0.5685 m, yaw 217.312 deg");
  EXPECT_EQ(text("(0.000000) can1 405#FFD6001900800000"), "RMP -> host: torques: left -0.038 N m, right 0.023 N m");
  EXPECT_EQ(text("(0.000000) can1 406#00010000018D0130"),
            "RMP -> host: power: mode tractor, gain light, UI battery 6.36 V, base battery 76.00 V");
  EXPECT_EQ(text("(0.000000) can1 407#00A6FF6400000000"), "RMP -> host: command echo: velocity 0.500 m/s, turn -20.000 deg/s");
}

TEST(RmpTraffic, CuStatusCommandsAndShutdown) {
  EXPECT_EQ(text("(0.000000) can1 680#0005008000003E57"), "RMP -> host: cu status: word1 128, word2 0, flags motors enabled");
  EXPECT_EQ(text("(0.000000) can1 680#0005000000000000"), "RMP -> host: cu status: word1 0, word2 0");
  EXPECT_EQ(text("(0.000000) can1 413#014CFFB200000000"),
            "host -> RMP: command: velocity 1.000 m/s, turn -10.000 deg/s, velocity counts 332, turn counts -78");
  EXPECT_EQ(text("(0.000000) can1 413#014CFFB200000000", RmpModel::Rmp50),
            "host -> RMP: command: velocity 0.828 m/s, turn -10.000 deg/s, velocity counts 332, turn counts -78");
  EXPECT_EQ(text("(0.000000) can1 413#0000000000100002"),
            "host -> RMP: command: velocity 0.000 m/s, turn 0.000 deg/s, velocity counts 0, turn counts 0, "
            "config operational mode, arg 2");
  EXPECT_EQ(text("(0.000000) can1 412#0000000000000000"), "host -> RMP: shutdown");
}

TEST(RmpTraffic, JsonNamesEachValueWithItsUnit) {
  auto a = message("(0.000000) can1 401#FFD9FFB2004E0000");
  ASSERT_TRUE(a);
  EXPECT_EQ(to_json(*a),
            R"({"id":"0x401","kind":"attitude","model":"rmp200","pitch_deg":-5,"pitch_rate_deg_s":-10,)"
            R"("roll_deg":10,"roll_rate_deg_s":0})");
  auto c = message("(0.000000) can1 413#014CFFB200320004");
  ASSERT_TRUE(c);
  EXPECT_EQ(to_json(*c),
            R"({"id":"0x413","kind":"command","model":"rmp200","velocity_m_s":1,"yaw_rate_deg_s":-10,)"
            R"("velocity_counts":332,"turn_counts":-78,"config":"reset integrators","config_arg":4})");
  auto w = message("(0.000000) can1 402#FCDE00640027FFFF", RmpModel::Rmp100);
  ASSERT_TRUE(w);
  EXPECT_EQ(to_json(*w), R"({"id":"0x402","kind":"wheel_rates","model":"rmp100","left_m_s":-2,)"
                         R"("right_m_s":0.24937655860349128,"yaw_rate_deg_s":5,"frame":65535})");
  auto s = message("(0.000000) can1 412#");
  ASSERT_TRUE(s);
  EXPECT_EQ(to_json(*s), R"({"id":"0x412","kind":"shutdown","model":"rmp200"})");
}

TEST(RmpTraffic, WhatIsNoRmpMessageIsSaidSo) {
  for (const char* s : {"(0.000000) can1 408#0000000000000000", "(0.000000) can1 12345678#0000000000000000",
                        "(0.000000) can1 401#R", "(0.000000) can1 401#00070002000200", "(0.000000) can1 401#5A5A000000000000",
                        "(0.000000) can1 406#0004000000000000", "(0.000000) can1 413#0000000000110000",
                        "(0.000000) can1 20000004#0000080000000000", "(0.000000) can1 003#850002000000"}) {
    auto l = parse_candump(s);
    ASSERT_TRUE(l) << s;
    auto m = describe(l->frame, RmpModel::Rmp200);
    EXPECT_FALSE(m) << s;
    if (!m) {
      EXPECT_NE(m.error().find("RMP frame"), std::string::npos) << m.error();
    }
  }
}

}  // namespace
}  // namespace pd::fw::rmp
