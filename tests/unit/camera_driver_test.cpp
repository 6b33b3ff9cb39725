#include <gtest/gtest.h>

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

}  // namespace
}  // namespace pd::drivers
