// MJPEG frames as UVC cameras send them: decoded through libturbojpeg, including frames that
// omit their Huffman tables; what does not decode is counted and dropped.
#include <gtest/gtest.h>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "drivers/camera/camera_driver.h"
#include "tests/support/queue_source.h"

namespace pd::drivers {
namespace {

cv::Mat test_image(int w, int h) {
  cv::Mat rgb(h, w, CV_8UC3);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      rgb.at<cv::Vec3b>(y, x) = {static_cast<uint8_t>(x * 255 / w), static_cast<uint8_t>(y * 255 / h),
                                 static_cast<uint8_t>(((x / 16 + y / 16) % 2) * 200)};
  return rgb;
}

FrameBuffer mjpeg(const cv::Mat& rgb, uint32_t seq) {
  cv::Mat bgr;
  cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
  std::vector<uint8_t> jpg;
  cv::imencode(".jpg", bgr, jpg, {cv::IMWRITE_JPEG_QUALITY, 90});
  FrameBuffer b;
  b.width = rgb.cols;
  b.height = rgb.rows;
  b.format = PixelFormat::Mjpeg;
  b.bytes = std::move(jpg);
  b.sequence = seq;
  return b;
}

// Removes every DHT (0xFFC4) segment, as UVC MJPEG frames come.
std::vector<uint8_t> without_huffman_tables(const std::vector<uint8_t>& j) {
  std::vector<uint8_t> out(j.begin(), j.begin() + 2);
  size_t i = 2;
  while (i + 4 <= j.size() && j[i] == 0xFF) {
    const uint8_t marker = j[i + 1];
    const size_t len = (size_t{j[i + 2]} << 8) | j[i + 3];
    if (marker == 0xDA) break;   // start of scan: the rest is entropy-coded data
    if (marker != 0xC4) out.insert(out.end(), j.begin() + static_cast<long>(i), j.begin() + static_cast<long>(i + 2 + len));
    i += 2 + len;
  }
  out.insert(out.end(), j.begin() + static_cast<long>(i), j.end());
  return out;
}

double psnr(const Image& a, const cv::Mat& b) {
  cv::Mat m(a.height, a.width, CV_8UC3, const_cast<uint8_t*>(a.pixels.data()));
  return cv::PSNR(m, b);
}

TEST(MjpegDecode, DecodesAFrameToRgb) {
  const cv::Mat rgb = test_image(640, 480);
  const FrameBuffer b = mjpeg(rgb, 1);
  auto img = to_rgb(b);
  ASSERT_TRUE(img) << img.error();
  EXPECT_EQ(img->width, 640);
  EXPECT_EQ(img->height, 480);
  // The same pixels OpenCV's decoder gives (channel order included), and close to the source
  // (hard chroma edges lose most to 4:2:0 subsampling).
  cv::Mat reference;
  cv::cvtColor(cv::imdecode(b.bytes, cv::IMREAD_COLOR), reference, cv::COLOR_BGR2RGB);
  EXPECT_GT(psnr(*img, reference), 40.0);
  EXPECT_GT(psnr(*img, rgb), 24.0);
  // A plain red frame decodes red.
  auto red = to_rgb(mjpeg(cv::Mat(64, 64, CV_8UC3, cv::Scalar(220, 20, 20)), 2));
  ASSERT_TRUE(red) << red.error();
  EXPECT_NEAR(red->pixels[0], 220, 4);
  EXPECT_NEAR(red->pixels[1], 20, 4);
  EXPECT_NEAR(red->pixels[2], 20, 4);
}

TEST(MjpegDecode, AFrameWithoutHuffmanTablesDecodesTheSame) {
  const cv::Mat rgb = test_image(320, 240);
  FrameBuffer full = mjpeg(rgb, 1);
  FrameBuffer bare = full;
  bare.bytes = without_huffman_tables(full.bytes);
  ASSERT_LT(bare.bytes.size(), full.bytes.size());   // the tables really are gone
  auto a = to_rgb(full), b = to_rgb(bare);
  ASSERT_TRUE(a) << a.error();
  ASSERT_TRUE(b) << b.error();
  EXPECT_EQ(a->pixels, b->pixels);   // the encoder used the standard tables the decoder fills in
}

using test::QueueSource;

TEST(MjpegDecode, CorruptTruncatedAndMislabelledFramesAreCountedAndDropped) {
  const cv::Mat rgb = test_image(320, 240);
  QueueSource src;
  FrameBuffer truncated = mjpeg(rgb, 0);
  truncated.bytes.resize(truncated.bytes.size() / 3);
  FrameBuffer garbage = mjpeg(rgb, 1);
  garbage.bytes.assign(500, 0x5A);
  FrameBuffer wrong_size = mjpeg(rgb, 2);
  wrong_size.width = 640;
  FrameBuffer corrupt = mjpeg(rgb, 3);
  for (size_t i = corrupt.bytes.size() / 2; i < corrupt.bytes.size() / 2 + 64; ++i) corrupt.bytes[i] = 0xFF;
  src.buffers = {truncated, garbage, wrong_size, corrupt, mjpeg(rgb, 4)};
  CameraDriver cam(src, 0);
  std::vector<std::string> errors;
  int good = 0;
  for (int i = 0; i < 5; ++i) {
    auto f = cam.next(std::chrono::milliseconds(0));
    if (!f) errors.push_back(f.error());
    else if (*f) ++good;
  }
  EXPECT_EQ(good, 1);
  ASSERT_EQ(errors.size(), 4u);
  EXPECT_NE(errors[0].find("frame 0: JPEG data"), std::string::npos) << errors[0];
  EXPECT_NE(errors[1].find("frame 1: 500 bytes without a JPEG start marker"), std::string::npos) << errors[1];
  EXPECT_NE(errors[2].find("frame 2: the JPEG is 320x240, the stream 640x240"), std::string::npos) << errors[2];
  EXPECT_NE(errors[3].find("frame 3: JPEG"), std::string::npos) << errors[3];
  EXPECT_EQ(cam.counters().bad_buffers, 4u);
  EXPECT_EQ(cam.counters().frames, 1u);
}

}  // namespace
}  // namespace pd::drivers
