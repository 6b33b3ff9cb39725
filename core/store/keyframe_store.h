#pragma once
// Keyframe images in memory tiers (paper, section IV; DESIGN.md "Memory tiers"). Every
// keyframe is on disk, durably; main memory holds as many decoded images as its quota allows,
// evicting the keyframes farthest from the current virtual view (texture memory, the third
// tier, is the model renderer's slots). A restarted site opens the same folder and has every
// keyframe back.
//
// Durability: a keyframe's file (image as PNG, camera, pose, capture time, behind a checked
// header) is written to a temporary file, fsynced and renamed; then the index (the ids and
// their newest poses) is rewritten the same way. `put` returns only after both: a keyframe
// reported stored survives a crash at any moment after. A crash before leaves at most an
// orphan file, which the next open adopts if intact.
#include <cstdint>
#include <expected>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "core/geometry/camera_model.h"
#include "core/geometry/pose.h"

namespace pd::store {

struct StoredKeyframe {
  uint32_t id = 0;
  int64_t capture_ns = 0;          // the site's clock
  geo::CameraIntrinsics camera;
  geo::Pose T_world_camera = geo::Pose::Identity();
  cv::Mat rgb;                     // raw (distorted) CV_8UC3
};

struct KeyframeStoreConfig {
  std::string dir;
  size_t main_memory_bytes = 512ull << 20;   // decoded images held at most
};

struct KeyframeStoreCounters {
  uint64_t stored = 0, loads = 0, evictions = 0, pose_updates = 0;
  uint64_t adopted = 0;            // intact files the index did not list (a crash between the two writes)
  uint64_t unreadable = 0;         // files that were not intact: kept aside as *.bad, never deleted
  uint64_t set_aside = 0;          // taken out by set_aside
};

class KeyframeStore {
 public:
  // Opens (creating) the folder and reads its index. Fails naming the file for a corrupt
  // index: nothing is deleted.
  static std::expected<std::unique_ptr<KeyframeStore>, std::string> open(KeyframeStoreConfig config);

  // Stores a keyframe durably; fails (storing nothing new) naming what was wrong.
  std::expected<void, std::string> put(const StoredKeyframe& k);
  // A refined pose for a stored keyframe (bundle adjustment), durable when it returns.
  std::expected<void, std::string> update_pose(uint32_t id, const geo::Pose& T_world_camera);
  // The keyframe, from main memory or read back from disk (and then held, within the quota).
  std::expected<std::shared_ptr<const StoredKeyframe>, std::string> get(uint32_t id);

  // Takes a keyframe out of the store without deleting anything: its file is renamed
  // FILE.SUFFIX (kept for whoever looks) and the index no longer lists it.
  std::expected<void, std::string> set_aside(uint32_t id, const std::string& suffix);

  // Eviction keeps the keyframes nearest this view in main memory.
  void set_view(const geo::Pose& T_world_view);

  std::vector<uint32_t> ids() const;
  const geo::Pose* pose(uint32_t id) const;
  std::vector<uint32_t> in_memory() const;
  size_t memory_bytes() const { return memory_bytes_; }
  const KeyframeStoreCounters& counters() const { return counters_; }
  const std::string& dir() const { return config_.dir; }

 private:
  explicit KeyframeStore(KeyframeStoreConfig c) : config_(std::move(c)) {}
  std::string path_of(uint32_t id) const;
  std::expected<void, std::string> write_index() const;
  void hold(const std::shared_ptr<const StoredKeyframe>& k);
  KeyframeStoreConfig config_;
  struct Entry {
    geo::Pose pose = geo::Pose::Identity();
    std::shared_ptr<const StoredKeyframe> image;   // null when not in main memory
  };
  std::map<uint32_t, Entry> entries_;
  size_t memory_bytes_ = 0;
  geo::Pose view_ = geo::Pose::Identity();
  KeyframeStoreCounters counters_;
};

}  // namespace pd::store
