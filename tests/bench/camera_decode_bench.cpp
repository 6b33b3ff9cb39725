// The camera's per-frame conversion at 640x480: YUYV (BT.601) to RGB, MJPEG through
// libturbojpeg (a frame of natural-looking content at quality 80, as UVC cameras send), and
// the RGB24 copy as the floor. At 30 Hz a frame has 33 ms; these are the fractions of it.
//   build/bin/camera_decode_bench [--benchmark_repetitions=5]
#include <benchmark/benchmark.h>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "drivers/camera/camera_driver.h"

namespace {

using namespace pd::drivers;

// Smooth gradients, edges and sensor-like noise: a JPEG of realistic size, not a flat one.
cv::Mat scene(int w, int h) {
  cv::Mat rgb(h, w, CV_8UC3);
  cv::RNG rng(3);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      rgb.at<cv::Vec3b>(y, x) = {static_cast<uint8_t>(128 + 100 * std::sin(x * 0.02)), static_cast<uint8_t>(y * 255 / h),
                                 static_cast<uint8_t>(((x / 40 + y / 40) % 2) * 160 + 40)};
  cv::Mat noise(h, w, CV_8UC3);
  rng.fill(noise, cv::RNG::NORMAL, 0, 4);
  rgb += noise;
  cv::circle(rgb, {w / 2, h / 2}, h / 4, {250, 250, 250}, 6);
  return rgb;
}

void BM_YuyvToRgb(benchmark::State& state) {
  FrameBuffer b{640, 480, 1280, PixelFormat::Yuyv, std::vector<uint8_t>(640 * 480 * 2), {}, 0};
  for (size_t i = 0; i < b.bytes.size(); ++i) b.bytes[i] = static_cast<uint8_t>(i * 7);
  for (auto _ : state) {
    auto img = to_rgb(b);
    benchmark::DoNotOptimize(img);
  }
}
BENCHMARK(BM_YuyvToRgb)->Unit(benchmark::kMillisecond);

void BM_MjpegDecode(benchmark::State& state) {
  cv::Mat bgr;
  cv::cvtColor(scene(640, 480), bgr, cv::COLOR_RGB2BGR);
  FrameBuffer b{640, 480, 0, PixelFormat::Mjpeg, {}, {}, 0};
  cv::imencode(".jpg", bgr, b.bytes, {cv::IMWRITE_JPEG_QUALITY, 80});
  for (auto _ : state) {
    auto img = to_rgb(b);
    if (!img) state.SkipWithError(img.error().c_str());
    benchmark::DoNotOptimize(img);
  }
  state.counters["jpeg_kB"] = static_cast<double>(b.bytes.size()) / 1024.0;
}
BENCHMARK(BM_MjpegDecode)->Unit(benchmark::kMillisecond);

void BM_Rgb24Copy(benchmark::State& state) {
  FrameBuffer b{640, 480, 1920, PixelFormat::Rgb24, std::vector<uint8_t>(640 * 480 * 3, 7), {}, 0};
  for (auto _ : state) {
    auto img = to_rgb(b);
    benchmark::DoNotOptimize(img);
  }
}
BENCHMARK(BM_Rgb24Copy)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
