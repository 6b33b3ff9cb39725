// The udev rules must grant exactly the devices the drivers know, in udev's lowercase hex.
#include <gtest/gtest.h>

#include <fstream>
#include <regex>
#include <set>

#include <fmt/format.h>

#include "firmware_iface/phantom_hid_report.h"
#include "firmware_iface/spacemouse_hid.h"

namespace pd {
namespace {

TEST(UdevRules, GrantTheBridgeAndEvery3DconnexionControllerInLowercaseHex) {
  std::ifstream in(PD_SOURCE_DIR "/udev/70-pd-hid.rules");
  ASSERT_TRUE(in);
  std::set<std::string> ids;
  const std::regex rule(R"re(^SUBSYSTEM=="hidraw", ATTRS\{idVendor\}=="([0-9a-f]{4})"(?:, ATTRS\{idProduct\}=="([0-9a-f]{4})")?, MODE="0660", GROUP="plugdev", TAG\+="uaccess"$)re");
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::smatch m;
    ASSERT_TRUE(std::regex_search(line, m, rule)) << "not a rule of the expected shape (lowercase hex ids): " << line;
    ids.insert(m[2].matched ? m[1].str() + ":" + m[2].str() : m[1].str() + ":*");
  }
  std::set<std::string> want = {fmt::format("{:04x}:{:04x}", fw::phantom::kVendorId, fw::phantom::kProductId),
                                fmt::format("{:04x}:*", fw::spacemouse::k3DconnexionVendorId)};
  for (const auto& d : fw::spacemouse::known_logitech_devices())
    want.insert(fmt::format("{:04x}:{:04x}", d.vendor_id, d.product_id));
  EXPECT_EQ(ids, want);
}

}  // namespace
}  // namespace pd
