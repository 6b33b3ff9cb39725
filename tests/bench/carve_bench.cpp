// Incremental carving on the shared workload (../shared/bench/carving-workload.md): per
// keyframe event (100 new points + 300 re-observations, ~400 rays) time, median and p95 in
// the windows that take the map from N-500 to N points for N = 1k, 5k, 20k; the batch
// rebuild on the final input (the incremental figure must be at least 20x better at 20k);
// removing 100 random points and moving 100 points by 5 mm at 20k; mesh extraction and
// delta; facet count; the median distance of facet centroids to the true surface.
//   build/bin/carve_bench [--seeds N] [--keyframes K] [--rays-one-by-one]
// (--rays-one-by-one: each ray its own version, as before Carver::add_rays)
#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <map>
#include <random>

#include <fmt/format.h>

#include "core/carve/carver.h"
#include "tests/support/carving_workload.h"

namespace {

using Clock = std::chrono::steady_clock;
double ms_since(Clock::time_point t) { return std::chrono::duration<double, std::milli>(Clock::now() - t).count(); }
double percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<size_t>(p * static_cast<double>(v.size())))];
}

}  // namespace

int main(int argc, char** argv) {
  using namespace pd;
  int seeds = 1, keyframes = 200;
  bool one_by_one = false;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--rays-one-by-one")) one_by_one = true;
    else if (!std::strcmp(argv[i], "--seeds") && i + 1 < argc) seeds = std::atoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--keyframes") && i + 1 < argc) keyframes = std::atoi(argv[++i]);
    else {
      fmt::print(stderr, "carve_bench: {}: unknown argument (--seeds N, --keyframes K, --rays-one-by-one)\n", argv[i]);
      return 2;
    }
  }
  // Per window: each seed's median, and every event of every seed (a window holds only five
  // events, so one seed's median swings from run to run; the pooled figure is the steadier).
  std::map<size_t, std::vector<double>> seed_medians, pooled;
  double all_ms = 0;   // every event of every seed: the steadiest figure to compare versions by
  size_t all_events = 0;
  for (int seed = 1; seed <= seeds; ++seed) {
    const auto w = test::make_carving_workload(static_cast<uint32_t>(seed), keyframes);
    carve::Carver c(test::carving_volume());
    struct Event {
      size_t points;   // after it
      double ms, insert_ms;
      double walks, cells_walked, stretches, hole_cells;   // the counters' growth over it
    };
    std::vector<Event> events;
    size_t points = 0;
    for (const auto& e : w.events) {
      const auto k0 = c.counters();   // walks every cell: outside the timing, once per side
      const auto t = Clock::now();
      (void)c.add_points(w.batch(e));
      const double insert_ms = ms_since(t);
      if (one_by_one) {
        for (uint32_t id : e.rays) (void)c.add_ray(id, e.camera);
      } else {
        (void)c.add_rays(e.camera, e.rays);   // as the map follower gives a keyframe's
      }
      const double ms = ms_since(t);
      const auto k1 = c.counters();
      auto grew = [](uint64_t a, uint64_t b) { return static_cast<double>(b - a); };
      events.push_back({points += e.new_points.size(), ms, insert_ms, grew(k0.ray_walks, k1.ray_walks),
                        grew(k0.cells_walked, k1.cells_walked), grew(k0.hole_stretches, k1.hole_stretches),
                        grew(k0.hole_cells_walked, k1.hole_cells_walked)});
    }
    fmt::print("seed {}: {} keyframes, {} points, {} rays, {} cells ({} carved), {} facets\n", seed, w.events.size(),
               c.counters().points, c.counters().rays, c.counters().cells, c.counters().carved_cells,
               c.counters().facets);
    double total = 0;
    for (const auto& e : events) total += e.ms;
    all_ms += total, all_events += events.size();
    fmt::print("  all {} events: {:.0f} ms, {:.2f} ms each on average\n", events.size(), total,
               total / static_cast<double>(std::max<size_t>(events.size(), 1)));
    fmt::print("  {} ray-cell tests done exactly, {} rays searched cell by cell, {} stretches in holes tested cell by cell\n",
               c.counters().unsure_crossings, c.counters().degenerate_walks, c.counters().refill_searches);
    fmt::print("  {} rays measured in a hole (not known by the cells' lists) of {} stretches walked through holes\n",
               c.counters().hole_rays_measured, c.counters().hole_stretches);
    for (size_t n : {1000u, 5000u, 20000u}) {
      std::vector<Event> win;
      for (const auto& e : events)
        if (e.points > n - 500 && e.points <= n) win.push_back(e);
      if (win.empty()) continue;
      auto median = [&](auto&& of) {
        std::vector<double> v;
        for (const auto& e : win) v.push_back(of(e));
        return percentile(v, 0.5);
      };
      std::vector<double> ms;
      for (const auto& e : win) ms.push_back(e.ms);
      seed_medians[n].push_back(percentile(ms, 0.5));
      pooled[n].insert(pooled[n].end(), ms.begin(), ms.end());
      fmt::print("  event at {:>5} points: median {:7.2f} ms, p95 {:7.2f} ms ({} events; per event {:.0f} segment walks "
                 "through {:.0f} cells, {:.0f} stretches re-applied in holes through {:.0f} cells, {:.0f}% in point "
                 "insertion, rays {:.2f} ms)\n",
                 n, percentile(ms, 0.5), percentile(ms, 0.95), win.size(), median([](const Event& e) { return e.walks; }),
                 median([](const Event& e) { return e.cells_walked; }), median([](const Event& e) { return e.stretches; }),
                 median([](const Event& e) { return e.hole_cells; }),
                 100 * median([](const Event& e) { return e.insert_ms / std::max(e.ms, 1e-9); }),
                 median([](const Event& e) { return e.ms - e.insert_ms; }));
    }
    auto t = Clock::now();
    const carve::Carver batch = c.rebuilt();
    const double rebuild = ms_since(t);
    const double last = events.back().ms;
    fmt::print("  batch rebuild at {} points: {:.0f} ms ({:.0f}x the last event)\n", c.counters().points, rebuild,
               rebuild / std::max(last, 1e-9));
    t = Clock::now();
    const carve::Mesh mesh = c.mesh();
    const double extract = ms_since(t);
    std::vector<double> d;
    for (const auto& tri : mesh.triangles)
      d.push_back(w.distance_to_surface((mesh.vertices[tri[0]] + mesh.vertices[tri[1]] + mesh.vertices[tri[2]]) / 3.0));
    fmt::print("  mesh: {} facets, extraction {:.1f} ms, centroid distance median {:.2f} mm, p95 {:.2f} mm\n",
               mesh.triangles.size(), extract, 1000 * percentile(d, 0.5), 1000 * percentile(d, 0.95));
    // Removals and moves at the final size.
    std::mt19937 rng(static_cast<uint32_t>(seed));
    std::vector<uint32_t> ids;
    for (const auto& e : w.events) ids.insert(ids.end(), e.new_points.begin(), e.new_points.end());
    std::shuffle(ids.begin(), ids.end(), rng);
    const uint64_t v = c.version();
    std::vector<double> moves, removes;
    std::normal_distribution<double> n(0, 0.005 / std::sqrt(3.0));
    for (size_t i = 0; i < 100; ++i) {
      t = Clock::now();
      (void)c.move_point(ids[i], w.points[ids[i]] + Eigen::Vector3d(n(rng), n(rng), n(rng)));
      moves.push_back(ms_since(t));
    }
    for (size_t i = 100; i < 200; ++i) {
      t = Clock::now();
      (void)c.remove_point(ids[i]);
      removes.push_back(ms_since(t));
    }
    t = Clock::now();
    const auto delta = c.delta_since(v);
    const double delta_ms = ms_since(t);
    fmt::print("  move by 5 mm: median {:.2f} ms, p95 {:.2f} ms; remove: median {:.2f} ms, p95 {:.2f} ms (100 each)\n",
               percentile(moves, 0.5), percentile(moves, 0.95), percentile(removes, 0.5), percentile(removes, 0.95));
    fmt::print("  delta over those 200 events: +{} -{} facets in {:.2f} ms\n", delta.added.size(), delta.removed.size(),
               delta_ms);
    (void)batch;
  }
  if (seeds > 1) {
    fmt::print("{} seeds, all {} events: {:.2f} ms each on average\n", seeds, all_events,
               all_ms / static_cast<double>(std::max<size_t>(all_events, 1)));
    for (const auto& [n, medians] : seed_medians) {
      const auto [lo, hi] = std::minmax_element(medians.begin(), medians.end());
      fmt::print("{} seeds, event at {:>5} points: the seeds' medians {:.2f} ms (median), {:.2f} to {:.2f} ms; all {} "
                 "events: median {:.2f} ms, p95 {:.2f} ms\n",
                 seeds, n, percentile(medians, 0.5), *lo, *hi, pooled[n].size(), percentile(pooled[n], 0.5),
                 percentile(pooled[n], 0.95));
    }
  }
  return 0;
}
