// The model on the link: what a snapshot and a typical delta cost to make at the remote and
// to apply at the console, and their size, at 1k, 5k and 20k map points (a mesh of about two
// facets per point, 8 keyframes of 640x480 as JPEG at quality 90).
//   model_sync_bench [--repeat N]
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <opencv2/imgproc.hpp>

#include "core/site/model_sync.h"

namespace {

using namespace pd;
using WallClock = std::chrono::steady_clock;

double ms_since(WallClock::time_point t) { return std::chrono::duration<double, std::milli>(WallClock::now() - t).count(); }

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

site::ModelContent make_content(int points, std::mt19937_64& rng) {
  site::ModelContent c;
  c.version = 1;
  std::uniform_real_distribution<double> u(-0.5, 0.5);
  for (int i = 1; i <= points; ++i) c.points.emplace_back(i, geo::Vec3(u(rng), u(rng), 0.1 * u(rng)));
  for (const auto& p : c.points) c.mesh_vertices.push_back(p);
  for (int i = 3; i <= points; ++i) {
    c.facets.push_back({uint32_t(i - 2), uint32_t(i - 1), uint32_t(i)});
    c.facets.push_back({uint32_t(i), uint32_t(i - 1), uint32_t(std::max(1, i - 3))});
  }
  for (uint32_t k = 1; k <= 8; ++k) {
    site::ModelContent::Keyframe kf;
    kf.id = k;
    kf.camera = geo::CameraIntrinsics::elbow_camera(640, 480);
    kf.T_world_camera = geo::look_at({0.1 * k, 0, 0.8}, {0, 0, 0}, {0, -1, 0});
    kf.rgb.create(480, 640, CV_8UC3);
    cv::randu(kf.rgb, 0, 255);
    cv::GaussianBlur(kf.rgb, kf.rgb, {0, 0}, 3.0);   // about as compressible as a camera image
    c.keyframes.push_back(kf);
  }
  return c;
}

// What bundle adjustment does between two updates: 2% of the points moved by 2 mm, a keyframe
// refined, a few facets replaced.
void change(site::ModelContent& c, std::mt19937_64& rng) {
  ++c.version;
  std::uniform_int_distribution<size_t> pick(0, c.points.size() - 1);
  for (size_t i = 0; i < c.points.size() / 50; ++i) c.points[pick(rng)].second.x() += 0.002;
  c.keyframes[0].T_world_camera.translation().y() += 0.001;
  for (int i = 0; i < 10; ++i) std::swap(c.facets[pick(rng) % c.facets.size()][1], c.facets[pick(rng) % c.facets.size()][2]);
}

}  // namespace

int main(int argc, char** argv) {
  int repeat = 5;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--repeat" && i + 1 < argc) {
      repeat = std::max(1, std::atoi(argv[++i]));
    } else {
      std::fprintf(stderr, "model_sync_bench: unknown flag '%s' (usage: model_sync_bench [--repeat N])\n", a.c_str());
      return 2;
    }
  }
  std::mt19937_64 rng(1);
  fmt::print("points facets | snapshot: KiB make_ms apply_ms | delta: KiB make_ms apply_ms\n");
  for (int n : {1000, 5000, 20000}) {
    site::ModelContent c = make_content(n, rng);
    std::vector<double> snap_make, snap_apply, delta_make, delta_apply;
    size_t snap_bytes = 0, delta_bytes = 0;
    for (int r = 0; r < repeat; ++r) {
      site::ModelPublisherConfig pc;
      pc.keyframes_per_update = 8;   // the whole model in one snapshot, to time it whole
      site::ModelPublisher pub(pc);
      site::ModelReplica replica;
      auto t = WallClock::now();
      auto s = pub.update(c);
      snap_make.push_back(ms_since(t));
      snap_bytes = s->ByteSizeLong();
      t = WallClock::now();
      if (auto a = replica.apply(*s); !a) {
        std::fprintf(stderr, "model_sync_bench: the snapshot did not apply: %s\n", a.error().c_str());
        return 1;
      }
      snap_apply.push_back(ms_since(t));
      change(c, rng);
      t = WallClock::now();
      auto d = pub.update(c);
      delta_make.push_back(ms_since(t));
      delta_bytes = d->ByteSizeLong();
      t = WallClock::now();
      if (auto a = replica.apply(*d); !a) {
        std::fprintf(stderr, "model_sync_bench: the delta did not apply: %s\n", a.error().c_str());
        return 1;
      }
      delta_apply.push_back(ms_since(t));
    }
    fmt::print("{:6d} {:6d} | {:8.0f} {:7.1f} {:8.1f} | {:5.1f} {:7.2f} {:8.2f}\n", n, c.facets.size(), snap_bytes / 1024.0,
               median(snap_make), median(snap_apply), delta_bytes / 1024.0, median(delta_make), median(delta_apply));
  }
  return 0;
}
