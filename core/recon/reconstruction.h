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

#include "core/recon/mapper.h"
#include "core/recon/tracker.h"

namespace pd::recon {

struct ReconConfig {
  TrackerConfig tracker;
  MapperConfig mapper;
  bool mapping_thread = true;   // false: the mapping runs inside process() (deterministic tests)
  size_t event_log = 1 << 20;   // events kept for readers that fall behind
};

struct ReconCounters {
  uint64_t frames = 0, tracked = 0, lost = 0, relocalisations = 0, bootstrapping = 0;
  uint64_t keyframes = 0, points = 0;
  uint64_t keyframes_skipped_busy = 0;   // novel and certain, but a keyframe was still waiting
  uint64_t global_adjustments = 0;
  double last_mapping_ms = 0;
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
  // Blocks until the mapper has handled every keyframe given to it.
  void wait_idle();
  ReconCounters counters() const;
  std::vector<MappingStats> mapping_stats() const;

  // Writes the map durably (temporary file, fsync, rename).
  std::expected<void, std::string> save(const std::string& path) const;
  // Replaces the map with the file's; on any error the current map stays as it was.
  std::expected<void, std::string> load(const std::string& path);

 private:
  void mapping_loop(std::stop_token stop);
  void map_keyframe(Keyframe kf);
  void adjust_globally(std::function<bool()> stop);
  void publish_locked();

  ReconConfig config_;
  Tracker tracker_;
  Mapper mapper_;

  mutable std::mutex map_mutex_;        // the map: held by the mapper while it works, and by save/load
  Map map_;

  mutable std::mutex publish_mutex_;    // short: the snapshot pointer and the event log
  std::shared_ptr<const MapSnapshot> snapshot_;
  std::deque<MapEvent> events_;
  uint64_t trimmed_through_ = 0;   // the newest event dropped from the log
  std::vector<MappingStats> stats_, global_stats_;
  int keyframes_since_global_ = 0;   // under map_mutex_

  std::mutex queue_mutex_;
  std::condition_variable_any queue_cv_;
  std::condition_variable idle_cv_;
  std::deque<Keyframe> queue_;
  bool busy_ = false;
  std::atomic<KeyframeId> next_keyframe_{1};

  mutable std::mutex counters_mutex_;
  ReconCounters counters_;
  std::jthread mapping_;
};

}  // namespace pd::recon
