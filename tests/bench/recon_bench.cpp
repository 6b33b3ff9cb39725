// Reconstruction at 640x480 on the mock camera's view of the bench along the standard motion:
// tracking one frame against a map of at least 2,000 points (the target: median at
// most 10 ms on one core; PTAM's tracker took 19.2 ms on its 2007 machine), its parts, and
// the mapping work per keyframe (local adjustment) and for a global adjustment.
//   build/bin/recon_bench [--benchmark_repetitions=5]
#include <benchmark/benchmark.h>

#include <cstdio>
#include <cstdlib>

#include <opencv2/imgproc.hpp>

#include "core/recon/mapper.h"
#include "core/recon/tracker.h"
#include "tests/support/standard_motion_camera.h"

namespace {

using namespace pd;

struct Frame {
  cv::Mat rgb, grey;
  geo::Pose prior;
  TimePoint time;
};

// Built once: the map after enough of the motion to hold 2,000 points, the tracker that
// built it, and the 60 frames that follow.
struct Workload {
  recon::TrackerConfig tracker_config;
  recon::MapperConfig mapper_config;
  std::unique_ptr<recon::Tracker> tracker;
  recon::Map map;
  std::shared_ptr<const recon::MapSnapshot> snapshot;
  std::vector<Frame> frames;
  recon::Keyframe candidate;   // a keyframe from the first of those frames, for the mapping benchmark
};

Workload& workload() {
  static Workload* w = [] {
    auto* out = new Workload;
    auto bench = test::StandardMotionCamera::create();
    if (!bench) {
      std::fprintf(stderr, "recon_bench: %s\n", bench.error().c_str());
      std::exit(1);
    }
    const auto& camera = (*bench)->camera();
    auto frame_at = [&](int k) {
      Frame f;
      const auto shot = (*bench)->shot(k);
      (void)(*bench)->render(k, shot.truth, f.rgb);
      cv::cvtColor(f.rgb, f.grey, cv::COLOR_RGB2GRAY);
      f.prior = shot.prior;
      f.time = shot.time;
      return f;
    };
    out->tracker_config.camera = camera;
    out->tracker = std::make_unique<recon::Tracker>(out->tracker_config);
    recon::Mapper mapper(out->mapper_config);
    int k = 0;
    recon::KeyframeId next = 1;
    for (; out->map.points().size() < 2000 && k < 30 * 60; ++k) {
      Frame f = frame_at(k);
      recon::Features features;
      const auto r = out->tracker->track(f.grey, f.prior, *out->map.snapshot(), features);
      if (r.keyframe.take())
        mapper.add_keyframe(out->map, recon::make_keyframe(next++, f.time, camera, f.rgb, f.grey, f.prior, r,
                                                           std::move(features)));
    }
    out->snapshot = out->map.snapshot();
    for (int i = 0; i < 60; ++i) out->frames.push_back(frame_at(k + i));
    recon::Features features;
    const auto r = out->tracker->track(out->frames[0].grey, out->frames[0].prior, *out->snapshot, features);
    out->candidate = recon::make_keyframe(next, out->frames[0].time, camera, out->frames[0].rgb, out->frames[0].grey,
                                          out->frames[0].prior, r, std::move(features));
    std::printf("recon_bench: map of %zu points, %zu keyframes after %d frames (%.1f s of the motion)\n",
                out->snapshot->points.size(), out->snapshot->keyframes.size(), k, k / 30.0);
    return out;
  }();
  return *w;
}

void BM_TrackFrame(benchmark::State& state) {
  Workload& w = workload();
  size_t i = 0;
  int inliers = 0, tracked = 0, n = 0;
  for (auto _ : state) {
    const Frame& f = w.frames[i++ % w.frames.size()];
    recon::Features features;
    const auto r = w.tracker->track(f.grey, f.prior, *w.snapshot, features);
    inliers += r.inliers;
    tracked += r.tracked;
    ++n;
  }
  state.counters["map_points"] = static_cast<double>(w.snapshot->points.size());
  state.counters["inliers"] = static_cast<double>(inliers) / n;
  state.counters["tracked"] = static_cast<double>(tracked) / n;
}
BENCHMARK(BM_TrackFrame)->Unit(benchmark::kMillisecond);

void BM_ExtractFeatures(benchmark::State& state) {
  Workload& w = workload();
  recon::FeatureExtractor x(w.tracker_config.features);
  size_t i = 0;
  for (auto _ : state) {
    auto f = x.extract(w.frames[i++ % w.frames.size()].grey, w.tracker_config.camera);
    benchmark::DoNotOptimize(f);
  }
}
BENCHMARK(BM_ExtractFeatures)->Unit(benchmark::kMillisecond);

void BM_MapKeyframe(benchmark::State& state) {
  Workload& w = workload();
  recon::Mapper mapper(w.mapper_config);
  int triangulated = 0, n = 0;
  for (auto _ : state) {
    state.PauseTiming();
    recon::Map copy = w.map;
    state.ResumeTiming();
    const auto s = mapper.add_keyframe(copy, w.candidate);
    triangulated += s.triangulated;
    ++n;
  }
  state.counters["new_points"] = static_cast<double>(triangulated) / n;
  state.counters["keyframes_per_s"] = benchmark::Counter(static_cast<double>(n), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_MapKeyframe)->Unit(benchmark::kMillisecond);

void BM_GlobalAdjustment(benchmark::State& state) {
  Workload& w = workload();
  recon::Mapper mapper(w.mapper_config);
  for (auto _ : state) {
    state.PauseTiming();
    recon::Map copy = w.map;
    state.ResumeTiming();
    benchmark::DoNotOptimize(mapper.adjust_globally(copy));
  }
  state.counters["keyframes"] = static_cast<double>(w.map.keyframes().size());
  state.counters["points"] = static_cast<double>(w.map.points().size());
}
BENCHMARK(BM_GlobalAdjustment)->Unit(benchmark::kMillisecond);

}  // namespace

int main(int argc, char** argv) {
  cv::setNumThreads(1);   // the figures are for one core, as the issue asks
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
