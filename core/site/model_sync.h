#pragma once
// The model crossing the link (DESIGN.md "Model on the link"): the remote's publisher sends
// what changed since the version the console holds; the console's replica applies an update
// only onto the version it was made from. The first update of every connection, and the one
// after the console asks for a resync, is a snapshot: a console that reconnects gets a
// snapshot and then deltas, never a gap.
//
// The publisher diffs the model against what it last sent rather than forwarding the map's
// event log: a diff is small when little changed, is a snapshot when nothing was sent, and
// cannot drift from what the console holds.
#include <array>
#include <cstdint>
#include <expected>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <unordered_map>
#include <unordered_set>
#include <vector>

#include <opencv2/core.hpp>

#include "core/geometry/camera_model.h"
#include "core/geometry/pose.h"
#include "core/link/messages.pb.h"
#include "core/predict/scene_model.h"
#include "drivers/clock.h"

namespace pd::site {

using VertexTriple = std::array<uint32_t, 3>;   // point ids, counter-clockwise seen from free space
struct VertexTripleHash {
  size_t operator()(const VertexTriple& t) const {
    return (size_t{t[0]} * 0x9E3779B97F4A7C15ull) ^ (size_t{t[1]} * 0xC2B2AE3D27D4EB4Full) ^ (size_t{t[2]} * 0x165667B19E3779F9ull);
  }
};
using FacetSet = std::unordered_set<VertexTriple, VertexTripleHash>;

// The remote's model as it stands: what the publisher diffs against what it sent.
struct ModelContent {
  struct Keyframe {
    uint32_t id = 0;
    TimePoint capture_time{};
    geo::CameraIntrinsics camera;
    geo::Pose T_world_camera = geo::Pose::Identity();
    cv::Mat rgb;   // raw (distorted) CV_8UC3; shared, never written. Empty: ask `fetch`
  };
  // The pixels of a keyframe whose `rgb` is empty (dropped from the remote's memory, kept in
  // its keyframe store), read when the publisher first sends it; may be called on the
  // publisher's thread while others use the store.
  std::function<std::expected<cv::Mat, std::string>(uint32_t id)> fetch;
  uint64_t version = 0;   // the source's: unchanged means nothing changed
  std::vector<std::pair<uint32_t, geo::Vec3>> points;
  std::vector<Keyframe> keyframes;
  std::vector<std::pair<uint32_t, geo::Vec3>> mesh_vertices;
  std::vector<VertexTriple> facets;
};

struct ModelPublisherConfig {
  double point_move_m = 0.001;        // smaller moves (bundle adjustment's nudges) are not sent
  double pose_move_m = 0.0005, pose_turn_rad = 0.001;
  int keyframes_per_update = 4;       // images per update (the rest follow): bounds a message's size
  size_t max_update_bytes = 4 << 20;  // points, mesh vertices and facets per update, about (the rest follow)
  int jpeg_quality = 90;              // keyframe images; 0: raw RGB
};

struct ModelPublisherCounters {
  uint64_t updates = 0, snapshots = 0, keyframes_sent = 0, encode_errors = 0;
  uint64_t fetch_errors = 0;   // a keyframe's pixels that `fetch` could not read (not sent; tried again)
  std::string last_fetch_error;
};

class ModelPublisher {
 public:
  explicit ModelPublisher(ModelPublisherConfig config = {}) : config_(config) {}
  // The next update is a snapshot (a new connection, a console's resync request).
  void reset();
  // What changed since the last update, or nothing when nothing did.
  std::optional<link::msg::ModelUpdate> update(const ModelContent& now);
  // Whether update() has something to send even if the content has not changed (keyframes
  // held back by the per-update bound, a snapshot due).
  bool pending() const { return snapshot_due_ || held_back_; }
  uint64_t version() const { return version_; }
  const ModelPublisherCounters& counters() const { return counters_; }

 private:
  ModelPublisherConfig config_;
  bool snapshot_due_ = true, held_back_ = false;
  uint64_t version_ = 0, diffed_ = UINT64_MAX;
  std::unordered_map<uint32_t, Eigen::Vector3f> points_;          // as sent
  std::map<uint32_t, geo::Pose> keyframes_;                       // as sent
  std::unordered_map<uint32_t, Eigen::Vector3f> mesh_vertices_;   // as sent
  FacetSet facets_;                                               // as sent
  ModelPublisherCounters counters_;
};

struct ModelReplicaCounters {
  uint64_t updates = 0, snapshots = 0;
  uint64_t refused = 0;   // a gap or a malformed update: a resync was asked for
  uint64_t ignored = 0;   // deltas while waiting for the snapshot
};

class ModelReplica {
 public:
  // What one update may carry (its images are decoded before it is applied): far above what
  // the publisher sends (4 images of the camera's size), far below what would exhaust memory.
  static constexpr int kMaxKeyframesPerUpdate = 16;
  static constexpr uint64_t kMaxPixelsPerUpdate = 16ull * 1920 * 1080;
  // Applies the update, or changes nothing and says why (a gap, a field out of order);
  // after a failure only a snapshot is taken, and resync_due() says so.
  std::expected<void, std::string> apply(const link::msg::ModelUpdate& u);
  // The console has nothing it can apply deltas to: ask for a snapshot.
  bool resync_due() const { return !synced_; }
  // Forget everything (a restarted remote): the next snapshot starts it again.
  void clear();
  uint64_t version() const { return version_; }
  // The model as the views take it; null before the first snapshot.
  std::shared_ptr<const predict::SceneModel> model() const { return model_; }
  const ModelReplicaCounters& counters() const { return counters_; }

 private:
  struct Keyframe {
    TimePoint capture_time{};
    predict::ModelKeyframe view;
  };
  struct State {
    std::unordered_map<uint32_t, Eigen::Vector3f> points;
    std::map<uint32_t, Keyframe> keyframes;
    std::map<uint32_t, Eigen::Vector3f> mesh_vertices;
    std::unordered_map<uint32_t, uint32_t> vertex_use;   // facets on each vertex
    FacetSet facets;
  };
  void rebuild(bool mesh_changed, bool keyframes_changed);
  bool synced_ = false;
  uint64_t version_ = 0;
  State state_;
  uint64_t mesh_serial_ = 0, keyframes_serial_ = 0;   // never reset: a view re-uploads on any change
  std::shared_ptr<const predict::SceneModel> model_;
  ModelReplicaCounters counters_;
};

// A facet's ids rotated so the smallest comes first: the same facet, the same orientation,
// one spelling.
VertexTriple canonical_facet(VertexTriple t);

}  // namespace pd::site
