#pragma once
// The mapping step PTAM runs between frames: a new keyframe joins the map, new points are
// triangulated against its nearest keyframes (matched along epipolar lines, with enough
// parallax), found again in the other local keyframes, then a local bundle adjustment runs
// and points that fail it are culled, each change an event.
#include <string>
#include <vector>

#include "core/recon/bundle_adjustment.h"
#include "core/recon/map.h"

namespace pd::recon {

struct MapperConfig {
  BaConfig ba;
  int local_keyframes = 6;          // adjusted: the new keyframe and its nearest ones
  int triangulation_neighbours = 3;
  double min_parallax_rad = 0.035;  // 2 deg
  double max_triangulation_px = 2.0;
  double max_epipolar_px = 1.5;
  int max_match_bits = 50;
  double match_ratio = 0.8;
  double fuse_radius_px = 4.0;
  double cull_error_px = 4.0;       // an observation this far off after adjustment goes
  double min_depth_m = 0.1, max_depth_m = 3.0;
  int point_limit = 1000000;
  int global_iterations = 10;
  int global_every = 5;             // keyframes between global adjustments (without a mapping thread)
};

struct MappingStats {
  int triangulated = 0, fused = 0, culled_observations = 0, culled_points = 0;
  BaResult ba;
  double ms = 0;
};

class Mapper {
 public:
  explicit Mapper(MapperConfig config) : config_(config) {}
  MappingStats add_keyframe(Map& map, Keyframe kf);
  // Every keyframe and point at once (PTAM runs it when the mapper has nothing else to do):
  // the kinematic priors of all keyframes together pin the map to the world. `stop` ends it early.
  MappingStats adjust_globally(Map& map, std::function<bool()> stop = {});
  const MapperConfig& config() const { return config_; }

 private:
  std::vector<KeyframeId> nearest_keyframes(const Map& map, const Keyframe& kf, int n) const;
  int triangulate_with(Map& map, KeyframeId a, KeyframeId b, std::vector<PointId>& created);
  int fuse(Map& map, const std::vector<PointId>& created, const std::vector<KeyframeId>& local);
  void adjust_and_cull(Map& map, const std::vector<KeyframeId>& local, const BaConfig& ba, MappingStats& stats);
  MapperConfig config_;
};

}  // namespace pd::recon
