#pragma once
// Online reconstruction at the remote site: the tracker runs on the caller's thread at frame
// rate; keyframes go to the mapper on its own thread (PTAM's split). Readers on any thread
// take a snapshot of the map, or the events since the last one they saw, without waiting on
// bundle adjustment.
#include <atomic>
#include <condition_variable>
#include <deque>
#include <expected>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>

#include "core/recon/map_file.h"
#include "core/recon/mapper.h"
#include "core/recon/tracker.h"

namespace pd::recon {

struct ReconConfig {
  TrackerConfig tracker;
  MapperConfig mapper;
  bool mapping_thread = true;   // false: the mapping runs inside process() (deterministic tests)
  size_t event_log = 1 << 18;   // events kept for readers that fall behind
  size_t stats_kept = 4096;     // mapping steps kept for mapping_stats()
};

struct ReconCounters {
  uint64_t frames = 0, tracked = 0, lost = 0, relocalisations = 0, bootstrapping = 0;
  uint64_t keyframes = 0, points = 0;
  uint64_t keyframes_skipped_busy = 0;   // novel and certain, but the mapper was still on the last one
  uint64_t keyframes_dropped_by_load = 0;   // made from a map that a load replaced
  uint64_t global_adjustments = 0;
  uint64_t mapping_errors = 0;           // a mapping step that threw; the map is as it was left
  std::string last_mapping_error;
};

class Reconstruction {
 public:
  explicit Reconstruction(ReconConfig config);
  ~Reconstruction();
  Reconstruction(const Reconstruction&) = delete;
  Reconstruction& operator=(const Reconstruction&) = delete;

  // One camera frame (RGB or grey, 8-bit) with the kinematic pose at its capture time.
  TrackResult process(const cv::Mat& image, TimePoint capture_time, const geo::Pose& T_world_prior);

  std::shared_ptr<const MapSnapshot> snapshot() const;
  // The events after `sequence`; empty when the log no longer reaches back that far (take a
  // snapshot instead).
  std::optional<std::vector<MapEvent>> events_since(uint64_t sequence) const;
  // Blocks until the mapper has handled every keyframe given to it (and any global
  // adjustment it then started, which runs whenever it has nothing else to do).
  void wait_idle();
  ReconCounters counters() const;
  std::vector<MappingStats> mapping_stats() const;

  // Writes the map durably (temporary file, fsync, rename); a global adjustment in progress
  // stops for it. With `images`, the keyframes' images go to its keep (under the map's lock,
  // so the file never names an image that is not kept) and the file names them by id.
  std::expected<void, std::string> save(const std::string& path, const KeyframeImages* images = nullptr) const;
  // Replaces the map with the file's; on any error the current map stays as it was. A
  // keyframe made from the old map and not yet mapped is dropped (its point ids are the old map's).
  std::expected<void, std::string> load(const std::string& path, const KeyframeImages* images = nullptr);
  // Drops these keyframes' pixels from the map (Map::drop_pixels) and publishes a snapshot
  // without them; ids it does not know, or already without pixels, are passed over. Returns
  // how many it dropped.
  size_t drop_pixels(const std::vector<KeyframeId>& ids);

 private:
  struct Pending {
    Keyframe keyframe;
    uint64_t generation = 0;   // of the map its tracking saw
  };
  void mapping_loop(std::stop_token stop);
  void map_keyframe(Pending p);
  void adjust_globally(const std::function<bool()>& stop);
  void publish_locked();
  void count_error(const char* what, const std::exception& e);

  ReconConfig config_;
  Tracker tracker_;
  Mapper mapper_;

  mutable std::mutex map_mutex_;        // the map: held by the mapper while it works, and by save/load
  Map map_;

  mutable std::mutex publish_mutex_;    // short: the snapshot pointer and the event log
  std::shared_ptr<const MapSnapshot> snapshot_;
  std::deque<MapEvent> events_;
  uint64_t trimmed_through_ = 0;   // the newest event dropped from the log
  KeyframeId handled_through_ = 0; // every keyframe up to this id was mapped (or dropped) before snapshot_
  std::deque<MappingStats> stats_;
  int keyframes_since_global_ = 0;   // under map_mutex_
  mutable std::atomic<int> map_wanted_{0};   // save/load waiting for map_mutex_: a global adjustment stops

  std::mutex queue_mutex_;           // the queue, the flags below, the generation
  std::condition_variable_any queue_cv_;
  std::condition_variable idle_cv_;
  std::deque<Pending> queue_;
  bool mapping_keyframe_ = false;    // popped and being mapped: not in any snapshot yet
  bool adjusting_ = false;           // a global adjustment (stops when a keyframe comes)
  std::atomic<uint64_t> generation_{0};   // bumped by each load
  std::atomic<KeyframeId> next_keyframe_{1};

  mutable std::mutex counters_mutex_;
  ReconCounters counters_;
  std::jthread mapping_;
};

}  // namespace pd::recon
