#include <gtest/gtest.h>

#include "firmware_iface/phantom_hid_report.h"

namespace pd::fw::phantom {
namespace {

TEST(PhantomInputReport, GoldenBytes) {
  InputReport r;
  r.sequence = 0x1234;
  r.status = kStatusHomed | kStatusMotorsEnabled;
  r.buttons = kButton1 | kInkwell;
  r.counts = {1, -1, 0x01020304, -100000, 0, 0x7FFFFFFF};
  const std::array<uint8_t, kInputReportSize> golden{
      0x01, 0x34, 0x12, 0x03, 0x05,                    //
      0x01, 0x00, 0x00, 0x00, 0xFF, 0xFF, 0xFF, 0xFF,  //
      0x04, 0x03, 0x02, 0x01, 0x60, 0x79, 0xFE, 0xFF,  //
      0x00, 0x00, 0x00, 0x00, 0xFF, 0xFF, 0xFF, 0x7F};
  EXPECT_EQ(encode_input(r), golden);
  auto d = decode_input(golden);
  ASSERT_TRUE(d);
  EXPECT_EQ(*d, r);
}

TEST(PhantomInputReport, MalformedReportsNameTheByte) {
  auto bytes = encode_input(InputReport{});
  auto truncated = decode_input(std::span<const uint8_t>(bytes.data(), 20));
  ASSERT_FALSE(truncated);
  EXPECT_NE(truncated.error().find("20 bytes, expected 29"), std::string::npos);
  bytes[0] = 0x07;
  auto wrong_id = decode_input(bytes);
  ASSERT_FALSE(wrong_id);
  EXPECT_NE(wrong_id.error().find("byte 0"), std::string::npos);
  bytes[0] = kInputReportId;
  bytes[4] = 0x80;
  auto buttons = decode_input(bytes);
  ASSERT_FALSE(buttons);
  EXPECT_NE(buttons.error().find("byte 4"), std::string::npos);
  EXPECT_FALSE(decode_input({}));
}

TEST(PhantomOutputReport, GoldenBytesAndClamp) {
  OutputReport r;
  r.force_milli = {1000, -250, 5000};   // the last beyond the device limit
  r.motors_enabled = true;
  const std::array<uint8_t, kOutputReportSize> golden{0x02, 0xE8, 0x03, 0x06, 0xFF, 0xE4, 0x0C, 0x01};
  EXPECT_EQ(encode_output(r), golden);
  auto d = decode_output(golden);
  ASSERT_TRUE(d);
  EXPECT_EQ(d->force_milli, (std::array<int16_t, 3>{1000, -250, 3300}));
  EXPECT_TRUE(d->motors_enabled);
}

TEST(PhantomOutputReport, DecoderRefusesForcesBeyondTheLimit) {
  std::array<uint8_t, kOutputReportSize> b{0x02, 0xE8, 0x03, 0x00, 0x00, 0xE5, 0x0C, 0x00};   // 3301 mN
  auto d = decode_output(b);
  ASSERT_FALSE(d);
  EXPECT_NE(d.error().find("bytes 5-6"), std::string::npos);
  b[6] = 0;
  b[7] = 0x02;
  EXPECT_FALSE(decode_output(b));
}

}  // namespace
}  // namespace pd::fw::phantom
