#pragma once
// Frame-rate tracking against the map (PTAM's tracker, with the arm's kinematics as the
// motion model): features on a grid, map points projected from the predicted pose and
// matched by descriptor within a window, PnP in RANSAC, a robust refinement weighing the
// kinematic prior, and the keyframe decision. When tracking fails the tracker is lost;
// it relocalises from the kinematic prior with a wide window and, failing that, by matching
// the nearest keyframe's features.
#include <optional>
#include <string>

#include <opencv2/core.hpp>

#include "core/recon/features.h"
#include "core/recon/keyframe_policy.h"
#include "core/recon/map.h"
#include "core/recon/pose_solver.h"

namespace pd::recon {

enum class TrackingState : uint8_t { Bootstrapping, Tracking, Lost };
const char* state_name(TrackingState s);

struct TrackerConfig {
  geo::CameraIntrinsics camera;
  FeatureConfig features;
  PoseSolverConfig solver;
  double prior_sigma_m = 0.001, prior_sigma_rad = 0.0035;   // the kinematics' noise
  double search_radius_px = 12;
  double fine_radius_px = 4;          // the second pass, around the first estimate
  double relocalise_radius_px = 40;
  int max_match_bits = 64;
  double match_ratio = 0.85;
  int min_inliers = 30;
  // Until the map has this many points from this many keyframes, the kinematics alone give
  // the pose: a map triangulated from two noisy kinematic poses misleads more than it helps.
  int min_map_points = 100;
  int bootstrap_keyframes = 3;
  double default_depth_m = 0.6;       // before any point is known
  KeyframePolicy keyframes;
};

struct TrackResult {
  TrackingState state = TrackingState::Bootstrapping;
  bool tracked = false;        // vision determined the pose
  bool relocalised = false;    // this frame ended a loss
  bool by_keyframe = false;    // ...by matching a keyframe's features, not around the prior
  geo::Pose T_world_camera;    // the best pose: vision's, or the corrected kinematic one
  int features = 0, matches = 0, inliers = 0;
  double scene_depth_m = 0;
  KeyframeDecision keyframe;
  bool keyframe_taken = false;
  std::vector<std::pair<int, PointId>> matched;   // feature -> point, inliers only
};

// A keyframe from a tracked frame: its image, features, the tracker's matches as observations
// of existing points, and the pose tracking gave it.
Keyframe make_keyframe(KeyframeId id, TimePoint capture_time, const geo::CameraIntrinsics& camera, const cv::Mat& image,
                       const cv::Mat& grey, const geo::Pose& T_world_prior, const TrackResult& r, Features features);

class Tracker {
 public:
  explicit Tracker(TrackerConfig config);
  // `prior`: the camera pose from the arm's kinematics at the capture time.
  TrackResult track(const cv::Mat& grey, const geo::Pose& prior, const MapSnapshot& map, Features& features);
  TrackingState state() const { return state_; }
  const TrackerConfig& config() const { return config_; }

 private:
  std::vector<Correspondence> match(const Features& f, const FeatureGrid& grid, const MapSnapshot& map,
                                    const geo::Pose& T_world_camera, double radius,
                                    std::vector<std::pair<int, PointId>>& pairs) const;
  std::optional<PoseEstimate> relocalise_by_keyframe(const Features& f, const MapSnapshot& map, const geo::Pose& near,
                                                     const PosePrior& prior, std::vector<Correspondence>& c,
                                                     std::vector<std::pair<int, PointId>>& pairs) const;
  TrackerConfig config_;
  FeatureExtractor extractor_;
  TrackingState state_ = TrackingState::Bootstrapping;
  geo::Pose correction_ = geo::Pose::Identity();   // vision from kinematics, at the last tracked frame
};

}  // namespace pd::recon
