#include <gtest/gtest.h>

#include <array>
#include <cstdlib>

#include "drivers/camera/camera_driver.h"
#include "tests/support/queue_source.h"

namespace pd::drivers {
namespace {

using test::QueueSource;

FrameBuffer yuyv(uint32_t seq, uint8_t y, uint8_t u, uint8_t v) {
  FrameBuffer b{4, 2, 8, PixelFormat::Yuyv, {}, {}, seq};
  for (int i = 0; i < 4; ++i) b.bytes.insert(b.bytes.end(), {y, u, y, v});
  return b;
}

TEST(CameraDriver, ConvertsYuyvWithBt601LimitedRange) {
  QueueSource src;
  src.buffers.push_back(yuyv(0, 235, 128, 128));   // white
  src.buffers.push_back(yuyv(1, 16, 128, 128));    // black
  src.buffers.push_back(yuyv(2, 81, 90, 240));     // BT.601 red
  CameraDriver cam(src, 3);
  auto white = cam.next(std::chrono::milliseconds(0));
  ASSERT_TRUE(white && *white);
  EXPECT_EQ((*white)->camera_id, 3);
  EXPECT_EQ((*white)->image.pixels[0], 255);
  EXPECT_EQ((*white)->image.pixels[2], 255);
  auto black = cam.next(std::chrono::milliseconds(0));
  ASSERT_TRUE(black && *black);
  EXPECT_EQ((*black)->image.pixels[1], 0);
  auto red = cam.next(std::chrono::milliseconds(0));
  ASSERT_TRUE(red && *red);
  EXPECT_GT((*red)->image.pixels[0], 240);
  EXPECT_LT((*red)->image.pixels[1], 15);
  EXPECT_LT((*red)->image.pixels[2], 15);
}

TEST(CameraDriver, CountsDropsAndRefusesShortBuffers) {
  QueueSource src;
  src.buffers.push_back({2, 2, 2, PixelFormat::Grey, {10, 20, 30, 40}, {}, 5});
  src.buffers.push_back({2, 2, 2, PixelFormat::Grey, {10, 20, 30}, {}, 8});
  CameraDriver cam(src, 0);
  auto a = cam.next(std::chrono::milliseconds(0));
  ASSERT_TRUE(a && *a);
  EXPECT_EQ((*a)->image.pixels, (std::vector<uint8_t>{10, 10, 10, 20, 20, 20, 30, 30, 30, 40, 40, 40}));
  auto b = cam.next(std::chrono::milliseconds(0));
  ASSERT_FALSE(b);
  EXPECT_NE(b.error().find("frame 8"), std::string::npos);
  EXPECT_EQ(cam.counters().dropped, 2u);
  EXPECT_EQ(cam.counters().bad_buffers, 1u);
  EXPECT_EQ(cam.counters().frames, 1u);
}

TEST(CameraDriver, ARestartedSequenceIsAResetNotFourBillionDrops) {
  QueueSource src;
  src.buffers.push_back({2, 1, 2, PixelFormat::Grey, {1, 2}, {}, 1000});
  src.buffers.push_back({2, 1, 2, PixelFormat::Grey, {1, 2}, {}, 0});
  CameraDriver cam(src, 0);
  ASSERT_TRUE(cam.next(std::chrono::milliseconds(0)));
  ASSERT_TRUE(cam.next(std::chrono::milliseconds(0)));
  EXPECT_EQ(cam.counters().dropped, 0u);
  EXPECT_EQ(cam.counters().sequence_resets, 1u);
}


// One Y'CbCr triple through each matrix and range: the colours a Rec. 709 or full-range source
// sends decode to the colours it meant, not to the 601-limited reading (up to 22 levels off).
TEST(CameraDriver, ConvertsYuyvByTheMatrixAndRangeTheDriverReports) {
  struct Case {
    YcbcrFormat f;
    uint8_t y, u, v;
    std::array<int, 3> rgb;
  };
  const Case cases[] = {
      {{YcbcrEncoding::Bt601, false}, 81, 90, 240, {255, 0, 0}},
      {{YcbcrEncoding::Bt709, false}, 63, 102, 240, {255, 0, 0}},     // BT.709 red, limited
      {{YcbcrEncoding::Bt709, false}, 173, 42, 26, {0, 255, 0}},      // BT.709 green, limited
      {{YcbcrEncoding::Bt709, false}, 32, 240, 118, {0, 0, 255}},     // BT.709 blue, limited
      {{YcbcrEncoding::Bt601, true}, 76, 85, 255, {255, 0, 0}},       // BT.601 red, full range
      {{YcbcrEncoding::Bt601, true}, 255, 128, 128, {255, 255, 255}},
      {{YcbcrEncoding::Bt601, true}, 0, 128, 128, {0, 0, 0}},
      {{YcbcrEncoding::Bt709, true}, 54, 99, 255, {255, 0, 0}},       // BT.709 red, full range
      {{YcbcrEncoding::Bt2020, false}, 74, 97, 240, {255, 0, 0}},     // BT.2020 red, limited
  };
  for (const auto& c : cases) {
    QueueSource src;
    FrameBuffer b = yuyv(0, c.y, c.u, c.v);
    b.ycbcr = c.f;
    src.buffers.push_back(b);
    CameraDriver cam(src, 0);
    auto f = cam.next(std::chrono::milliseconds(0));
    ASSERT_TRUE(f && *f);
    for (int k = 0; k < 3; ++k)
      EXPECT_NEAR((*f)->image.pixels[k], c.rgb[k], 3)
          << ycbcr_encoding_name(c.f.encoding) << (c.f.full_range ? " full" : " limited") << " channel " << k;
  }
  // The same bytes read as 601 limited are far off: the reason this matters.
  QueueSource src;
  src.buffers.push_back(yuyv(0, 173, 42, 26));
  CameraDriver cam(src, 0);
  auto f = cam.next(std::chrono::milliseconds(0));
  ASSERT_TRUE(f && *f);
  EXPECT_GT(std::abs((*f)->image.pixels[0] - 0) + std::abs((*f)->image.pixels[2] - 0), 20);
}

}  // namespace
}  // namespace pd::drivers
