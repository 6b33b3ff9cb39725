#pragma once
// The reconstruction's map: 3D points, keyframes, which keyframe sees which point, and the
// stream of changes that the carving, the renderer and the link follow.
//
// Only the mapping thread changes the map. Other threads read immutable snapshots (a shared
// pointer, swapped when the map changes), so tracking at frame rate never waits on bundle
// adjustment, and a reader can keep a snapshot as long as it likes.
#include <cstdint>
#include <memory>
#include <optional>
#include <unordered_map>
#include <vector>

#include <opencv2/core.hpp>

#include "core/geometry/camera_model.h"
#include "core/geometry/pose.h"
#include "core/recon/features.h"
#include "drivers/clock.h"

namespace pd::recon {

using PointId = uint32_t;      // 0 is "no point"
using KeyframeId = uint32_t;

// What a keyframe keeps of its frame; immutable once made, shared by every snapshot.
struct KeyframeImage {
  KeyframeId id = 0;
  TimePoint capture_time{};
  geo::CameraIntrinsics camera;
  cv::Mat rgb;    // the raw (distorted) image, for texturing; empty once dropped (Map::drop_pixels)
  cv::Mat grey;
  Features features;
  geo::Pose T_world_prior;   // the kinematic pose it was taken at
};

struct Keyframe {
  std::shared_ptr<const KeyframeImage> image;
  geo::Pose T_world_camera;          // refined by bundle adjustment
  std::vector<PointId> point_of;     // per feature; 0 where the feature is no map point
  double median_depth = 0;           // of the points it sees, m
  KeyframeId id() const { return image->id; }
};

struct Observation {
  KeyframeId keyframe = 0;
  int feature = 0;
};

struct MapPoint {
  PointId id = 0;
  geo::Vec3 X = geo::Vec3::Zero();
  Descriptor descriptor{};            // from its newest observation
  std::vector<Observation> observations;
};

enum class MapEventKind : uint8_t {
  PointAdded,      // id, position, observers: the centres of the keyframes that see it
  PointMoved,      // id, new position
  PointRemoved,    // id
  KeyframeAdded,   // id, position (camera centre), points: what it sees
  PoseRefined,     // id (a keyframe), position (its new camera centre)
  ObservationAdded,// id (a point), keyframe, position: the keyframe's centre (a new ray)
  ObservationRemoved,  // id (a point), keyframe: bundle adjustment could not explain it
  MapReset,        // a map was loaded: everything before is void
};

struct MapEvent {
  uint64_t sequence = 0;
  MapEventKind kind = MapEventKind::PointAdded;
  uint32_t id = 0;
  KeyframeId keyframe = 0;
  geo::Vec3 position = geo::Vec3::Zero();
  std::vector<geo::Vec3> observers;
  std::vector<PointId> points;
};

const char* event_name(MapEventKind k);

struct SnapshotPoint {
  PointId id = 0;
  geo::Vec3 X;
  Descriptor descriptor;
  uint32_t observations = 0;
};

struct MapSnapshot {
  uint64_t version = 0;       // the sequence of the last event it includes
  std::vector<SnapshotPoint> points;
  std::vector<Keyframe> keyframes;
  std::unordered_map<PointId, size_t> point_index;
  uint64_t pixels_dropped = 0;   // keyframes whose pixels the map has dropped, over its life
  const SnapshotPoint* point(PointId id) const;
};

class Map {
 public:
  PointId add_point(const geo::Vec3& X, const Descriptor& d, std::vector<Observation> obs);
  void move_point(PointId id, const geo::Vec3& X);
  void remove_point(PointId id);
  KeyframeId next_keyframe_id() const { return next_keyframe_; }
  // False, changing nothing, when a keyframe with its id is already in the map.
  bool add_keyframe(Keyframe kf);
  // False when the feature already is another point, or either is unknown.
  bool add_observation(PointId id, Observation o);
  void remove_observation(PointId id, KeyframeId kf);
  void set_keyframe_pose(KeyframeId id, const geo::Pose& T);
  void refresh_depth(KeyframeId id);
  // Drops a keyframe's pixels (rgb, grey) from memory and keeps the rest (features, poses):
  // for a keyframe whose image is durable elsewhere (the remote's keyframe store, which holds
  // as many decoded as its main-memory quota allows). Snapshots taken before keep theirs. No
  // event: what the map says is unchanged. False when unknown or already without pixels.
  bool drop_pixels(KeyframeId id);

  const std::unordered_map<PointId, MapPoint>& points() const { return points_; }
  std::unordered_map<PointId, MapPoint>& points() { return points_; }
  const std::vector<Keyframe>& keyframes() const { return keyframes_; }
  const Keyframe* keyframe(KeyframeId id) const;
  Keyframe* keyframe(KeyframeId id);

  // The events since the last take; they are numbered from 1 over the map's life.
  std::vector<MapEvent> take_events();
  uint64_t last_sequence() const { return sequence_; }
  std::shared_ptr<const MapSnapshot> snapshot() const;

  // For loading: a map with these contents, ids continuing after the largest.
  static Map restore(std::vector<Keyframe> keyframes, std::vector<MapPoint> points, uint64_t sequence);
  void emit_reset();
  void continue_after(uint64_t sequence) { sequence_ = sequence; }

 private:
  MapEvent& emit(MapEventKind k, uint32_t id);
  std::unordered_map<PointId, MapPoint> points_;
  std::vector<Keyframe> keyframes_;
  std::unordered_map<KeyframeId, size_t> keyframe_index_;
  PointId next_point_ = 1;
  KeyframeId next_keyframe_ = 1;
  uint64_t sequence_ = 0;
  uint64_t pixels_dropped_ = 0;
  std::vector<MapEvent> pending_;
};

}  // namespace pd::recon
