#include <gtest/gtest.h>

#include "console/common/master_config.h"

namespace pd::console {
namespace {

TEST(MasterConfig, TheMostSpecificEntryWinsAndMissingKeysKeepTheConvention) {
  const std::string text = R"({"devices": {
      "256f:c635": {"axes": {"vx": "-X", "wz": "+Rz"}, "gain": {"vx": 0.5}, "dead_band": 0.1, "clutch_button": 2},
      "256f:*": {"dead_band": 0.2},
      "default": {"clutch_button": 0}}})";
  auto exact = master_config_from_json(text, "m.json", 0x256F, 0xC635);
  ASSERT_TRUE(exact) << exact.error();
  EXPECT_EQ(exact->axes[0].source, 0x30);
  EXPECT_EQ(exact->axes[0].sign, -1.0);
  EXPECT_EQ(exact->axes[0].gain, 0.5);
  EXPECT_EQ(exact->axes[5].source, 0x35);
  EXPECT_EQ(exact->axes[1].source, drivers::Hid6DofConfig::for_3dconnexion().axes[1].source);
  EXPECT_EQ(exact->dead_band, 0.1);
  EXPECT_EQ(exact->clutch_button, 2);
  auto vendor = master_config_from_json(text, "m.json", 0x256F, 0xC62E);
  ASSERT_TRUE(vendor);
  EXPECT_EQ(vendor->dead_band, 0.2);
  EXPECT_EQ(vendor->clutch_button, 1);
  auto other = master_config_from_json(text, "m.json", 0x046D, 0xC626);
  ASSERT_TRUE(other);
  EXPECT_EQ(other->clutch_button, 0);
  auto none = master_config_from_json("{}", "m.json", 1, 2);
  ASSERT_TRUE(none);
  EXPECT_EQ(none->dead_band, drivers::Hid6DofConfig::for_3dconnexion().dead_band);
}

TEST(MasterConfig, ErrorsNameTheFileAndTheKey) {
  struct Case {
    const char* json;
    const char* expect;
  };
  const Case cases[] = {
      {"{", "m.json: not JSON"},
      {R"({"device": {}})", "m.json: device: unknown key"},
      {R"({"devices": {"256F:C635": {}}})", "devices.256F:C635: not \"vvvv:pppp\""},
      {R"({"devices": {"default": {"axes": {"vx": "X"}}}})", "devices.default.axes.vx: 'X' must be a sign"},
      {R"({"devices": {"default": {"axes": {"vx": "+W"}}}})", "devices.default.axes.vx: '+W' names no axis"},
      {R"({"devices": {"default": {"dead_band": 0.95}}})", "devices.default: dead_band 0.95"},
      {R"({"devices": {"default": {"clutch_button": 1.5}}})", "devices.default.clutch_button: expected an integer"},
      {R"({"devices": {"default": {"gain": {"wx": 11}}}})", "devices.default: axis wx: gain 11"},
      {R"({"devices": {"default": {"speed": 1}}})", "devices.default.speed: unknown key"},
      {R"({"devices": {"046d:c626": {"dead_band": -1}}})", "devices.046d:c626: dead_band -1"},   // not this device's entry
      // Found by tests/fuzz/config_fuzz: a number beyond a double threw out of the parser (the
      // console ended in std::terminate), and a button beyond an int wrapped to button 1.
      {R"({"devices": {"default": {"gain": {"wz": 21e400}}}})", "m.json: not JSON"},
      {R"({"devices": {"default": {"clutch_button": 4294967297}}})", "devices.default.clutch_button: 4294967297 (0 for none"},
      {R"({"devices": {"default": {"clutch_button": -4294967295}}})", "devices.default.clutch_button: -4294967295 (0 for none"},
  };
  for (const Case& c : cases) {
    auto r = master_config_from_json(c.json, "m.json", 0x256F, 0xC635);
    ASSERT_FALSE(r) << c.json;
    EXPECT_NE(r.error().find(c.expect), std::string::npos) << r.error();
  }
  EXPECT_NE(load_master_config("/nonexistent/m.json", 1, 2).error().find("/nonexistent/m.json: cannot read"),
            std::string::npos);
}

}  // namespace
}  // namespace pd::console
