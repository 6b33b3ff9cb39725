#include <gtest/gtest.h>

#include "console/sim/rig_config.h"

namespace pd::sim {
namespace {

TEST(RigConfig, DefaultsRoundTripThroughJson) {
  RigConfig c;
  c.reach_m = 1.2;
  c.hand_eye_rotation_deg = {2.0, -3.0, 4.0};
  auto back = rig_config_from_json(to_json(c), "test");
  ASSERT_TRUE(back) << back.error();
  EXPECT_EQ(back->reach_m, 1.2);
  EXPECT_TRUE(back->hand_eye().isApprox(c.hand_eye()));
  EXPECT_TRUE(back->home().isApprox(c.home()));
  EXPECT_EQ(to_json(*back), to_json(c));
}

TEST(RigConfig, PartialFilesKeepTheOtherDefaults) {
  auto c = rig_config_from_json(nlohmann::json::parse(R"({"camera": {"fps": 60}})"), "f.json");
  ASSERT_TRUE(c) << c.error();
  EXPECT_EQ(c->camera_fps, 60.0);
  EXPECT_EQ(c->teleop_translation_scale, RigConfig{}.teleop_translation_scale);
}

TEST(RigConfig, MistakesAreNamedByFileAndKey) {
  const std::pair<const char*, const char*> cases[] = {
      {R"({"camera": {"fsp": 30}})", "f.json: camera.fsp: unknown key"},
      {R"({"arm": {"reach_m": "far"}})", "f.json: arm.reach_m: expected a number"},
      {R"({"arm": {"reach_m": 40}})", "f.json: arm.reach_m: 40 is outside"},
      {R"({"arm": {"model": "wam9"}})", "f.json: arm.model: 'wam9' is not one of 'carrier6'"},
      {R"({"arm": {"hand_eye": {"translation_m": [0, 1]}}})", "f.json: arm.hand_eye.translation_m: expected [x, y, z]"},
      {R"({"arm": {"home": {"eye_m": [0, 0, 0]}}})", "f.json: arm.home: eye_m and target_m coincide"},
      {R"({"teleop": 3})", "f.json: teleop: expected an object"},
      {R"([1, 2])", "f.json: expected a JSON object"},
  };
  for (const auto& [text, message] : cases) {
    auto c = rig_config_from_json(nlohmann::json::parse(text), "f.json");
    ASSERT_FALSE(c) << text;
    EXPECT_NE(c.error().find(message), std::string::npos) << c.error();
  }
}

TEST(RigConfig, UnreadableFilesAreClearErrors) {
  auto missing = load_rig_config("/nonexistent/rig.json");
  ASSERT_FALSE(missing);
  EXPECT_NE(missing.error().find("/nonexistent/rig.json: cannot read: No such file or directory"), std::string::npos);
}

}  // namespace
}  // namespace pd::sim
