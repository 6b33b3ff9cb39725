// The plane warp at 640x480: pose -> homography -> warped image, as the predictor runs it
// once per displayed frame (Arg: the exact map's grid step; the predictor uses 16). The
// issue's target is at most 1 ms per frame on one core. BM_RemapOnly is OpenCV's resampling
// alone with a ready map, the floor under any remap-based warp: compare within one run.
//   build/bin/plane_warp_bench                  (one core: OpenCV threading off)
//   build/bin/plane_warp_bench --threads=all    (OpenCV's default thread pool)
#include <benchmark/benchmark.h>

#include <cstring>
#include <numbers>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "core/predict/plane_warp.h"

namespace {

using namespace pd;

constexpr double kDeg = std::numbers::pi / 180.0;

struct Fixture {
  geo::CameraIntrinsics cam = geo::CameraIntrinsics::elbow_camera(640, 480);
  cv::Mat src = cv::Mat(480, 640, CV_8UC3);
  geo::Pose from = geo::look_at({0.02, -0.03, 0.85}, {0, 0, 0}, {0, -1, 0});
  Fixture() { cv::randu(src, 0, 255); }
  // A different desired pose every frame, as while the operator moves.
  geo::Pose desired(int64_t i) const {
    const double s = 0.001 * static_cast<double>(i % 1000);
    return geo::make_pose(from.linear() * geo::rot_y(3 * kDeg * s) * geo::rot_x(-2 * kDeg * s),
                          from.translation() + geo::Vec3(0.06 * s, -0.03 * s, -0.02 * s));
  }
};

void BM_PlaneWarp640x480(benchmark::State& state) {
  Fixture f;
  predict::PlaneWarp warp(f.cam, static_cast<int>(state.range(0)));
  const predict::Plane plane = predict::fronto_parallel_plane(f.from, 0.8);
  cv::Mat out;
  int64_t i = 0;
  for (auto _ : state) {
    if (auto r = warp.warp(f.src, f.cam, f.from, f.desired(i++), plane, out); !r) {
      state.SkipWithError(r.error().c_str());
      break;
    }
    benchmark::DoNotOptimize(out.data);
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_PlaneWarp640x480)->Arg(8)->Arg(16)->Unit(benchmark::kMicrosecond);

// The resampling alone, with a ready fixed-point map: the floor under the warp.
void BM_RemapOnly640x480(benchmark::State& state) {
  Fixture f;
  cv::Mat mx(480, 640, CV_32F), my(480, 640, CV_32F);
  for (int y = 0; y < 480; ++y)
    for (int x = 0; x < 640; ++x) mx.at<float>(y, x) = x * 0.97f + 5.3f, my.at<float>(y, x) = y * 1.02f - 2.1f;
  cv::Mat m1, m2, out;
  cv::convertMaps(mx, my, m1, m2, CV_16SC2);
  for (auto _ : state) {
    cv::remap(f.src, out, m1, m2, cv::INTER_LINEAR, cv::BORDER_CONSTANT);
    benchmark::DoNotOptimize(out.data);
  }
}
BENCHMARK(BM_RemapOnly640x480)->Unit(benchmark::kMicrosecond);

void BM_Homography(benchmark::State& state) {
  Fixture f;
  const predict::Plane plane = predict::fronto_parallel_plane(f.from, 0.8);
  int64_t i = 0;
  for (auto _ : state) benchmark::DoNotOptimize(predict::plane_homography(f.from, f.desired(i++), plane));
}
BENCHMARK(BM_Homography);

}  // namespace

int main(int argc, char** argv) {
  bool all_threads = false;
  std::vector<char*> rest;
  for (int i = 0; i < argc; ++i) {
    if (std::strcmp(argv[i], "--threads=all") == 0) all_threads = true;
    else rest.push_back(argv[i]);
  }
  if (!all_threads) cv::setNumThreads(0);   // one core: every OpenCV call runs sequentially
  int n = static_cast<int>(rest.size());
  benchmark::Initialize(&n, rest.data());
  if (benchmark::ReportUnrecognizedArguments(n, rest.data())) return 2;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
