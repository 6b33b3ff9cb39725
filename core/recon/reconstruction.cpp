#include "core/recon/reconstruction.h"

#include <opencv2/imgproc.hpp>

#include "core/recon/map_file.h"

namespace pd::recon {

Reconstruction::Reconstruction(ReconConfig config)
    : config_(std::move(config)), tracker_(config_.tracker), mapper_(config_.mapper),
      snapshot_(std::make_shared<MapSnapshot>()) {
  if (config_.mapping_thread) mapping_ = std::jthread([this](std::stop_token st) { mapping_loop(st); });
}

Reconstruction::~Reconstruction() {
  if (mapping_.joinable()) {
    mapping_.request_stop();
    queue_cv_.notify_all();
    mapping_.join();
  }
}

void Reconstruction::publish_locked() {
  auto snap = map_.snapshot();
  auto events = map_.take_events();
  std::lock_guard lock(publish_mutex_);
  snapshot_ = std::move(snap);
  for (auto& e : events) events_.push_back(std::move(e));
  while (events_.size() > config_.event_log) {
    trimmed_through_ = events_.front().sequence;
    events_.pop_front();
  }
}

void Reconstruction::count_error(const char* what, const std::exception& e) {
  std::lock_guard c(counters_mutex_);
  ++counters_.mapping_errors;
  counters_.last_mapping_error = std::string(what) + ": " + e.what();
}

void Reconstruction::map_keyframe(Pending p) {
  std::lock_guard lock(map_mutex_);
  const KeyframeId id = p.keyframe.id();
  if (p.generation != generation_) {
    {
      std::lock_guard c(counters_mutex_);
      ++counters_.keyframes_dropped_by_load;
    }
    std::lock_guard pl(publish_mutex_);
    handled_through_ = std::max(handled_through_, id);
    return;
  }
  MappingStats s;
  try {
    s = mapper_.add_keyframe(map_, std::move(p.keyframe));
  } catch (const std::exception& e) {
    count_error("mapping a keyframe", e);
  }
  ++keyframes_since_global_;
  publish_locked();
  {
    std::lock_guard pl(publish_mutex_);
    handled_through_ = std::max(handled_through_, id);
  }
  {
    std::lock_guard c(counters_mutex_);
    counters_.keyframes = map_.keyframes().size();
    counters_.points = map_.points().size();
  }
  std::lock_guard pl(publish_mutex_);
  stats_.push_back(std::move(s));
  while (stats_.size() > config_.stats_kept) stats_.pop_front();
}

void Reconstruction::adjust_globally(const std::function<bool()>& stop) {
  std::lock_guard lock(map_mutex_);
  try {
    mapper_.adjust_globally(map_, stop);
  } catch (const std::exception& e) {
    count_error("a global adjustment", e);
  }
  keyframes_since_global_ = 0;
  publish_locked();
  std::lock_guard c(counters_mutex_);
  counters_.points = map_.points().size();
  ++counters_.global_adjustments;
}

void Reconstruction::mapping_loop(std::stop_token stop) {
  while (true) {
    Pending p;
    {
      std::unique_lock lock(queue_mutex_);
      queue_cv_.wait(lock, stop, [&] { return !queue_.empty(); });
      if (stop.stop_requested()) return;
      p = std::move(queue_.front());
      queue_.pop_front();
      mapping_keyframe_ = true;
    }
    map_keyframe(std::move(p));
    bool waiting = false;
    {
      std::lock_guard lock(queue_mutex_);
      mapping_keyframe_ = false;
      waiting = !queue_.empty();
      adjusting_ = !waiting;
    }
    // Nothing else to do: adjust everything, until a keyframe comes or save/load wants the map.
    if (!waiting) {
      adjust_globally([this, &stop] {
        if (stop.stop_requested() || map_wanted_ > 0) return true;
        std::lock_guard lock(queue_mutex_);
        return !queue_.empty();
      });
      std::lock_guard lock(queue_mutex_);
      adjusting_ = false;
    }
    idle_cv_.notify_all();
  }
}

TrackResult Reconstruction::process(const cv::Mat& image, TimePoint capture_time, const geo::Pose& T_world_prior) {
  cv::Mat grey;
  if (image.channels() == 3)
    cv::cvtColor(image, grey, cv::COLOR_RGB2GRAY);
  else
    grey = image;
  const uint64_t generation = generation_;
  std::shared_ptr<const MapSnapshot> snap;
  KeyframeId handled = 0;
  {
    std::lock_guard lock(publish_mutex_);
    snap = snapshot_;
    handled = handled_through_;
  }
  Features features;
  TrackResult r = tracker_.track(grey, T_world_prior, *snap, features);
  {
    std::lock_guard c(counters_mutex_);
    ++counters_.frames;
    counters_.tracked += r.tracked;
    counters_.lost += r.state == TrackingState::Lost;
    counters_.relocalisations += r.relocalised;
    counters_.bootstrapping += r.state == TrackingState::Bootstrapping;
  }
  if (!r.keyframe.take()) return r;
  // Novel against a snapshot that holds every keyframe made so far, or the last one may be
  // this frame's twin (a global adjustment in progress gives way; a keyframe being mapped
  // does not).
  const bool idle = handled + 1 >= next_keyframe_;
  if (!idle) {
    // PTAM's rule: one keyframe at a time; the next novel frame will do.
    std::lock_guard c(counters_mutex_);
    ++counters_.keyframes_skipped_busy;
    return r;
  }
  Keyframe kf = make_keyframe(next_keyframe_++, capture_time, tracker_.config().camera, image, grey, T_world_prior, r,
                              std::move(features));
  r.keyframe_taken = true;
  if (config_.mapping_thread) {
    {
      std::lock_guard lock(queue_mutex_);
      queue_.push_back({std::move(kf), generation});
    }
    queue_cv_.notify_one();
  } else {
    map_keyframe({std::move(kf), generation});
    bool due = false;
    {
      std::lock_guard lock(map_mutex_);
      due = keyframes_since_global_ >= config_.mapper.global_every;
    }
    if (due) adjust_globally({});
  }
  return r;
}

std::shared_ptr<const MapSnapshot> Reconstruction::snapshot() const {
  std::lock_guard lock(publish_mutex_);
  return snapshot_;
}

std::optional<std::vector<MapEvent>> Reconstruction::events_since(uint64_t sequence) const {
  std::lock_guard lock(publish_mutex_);
  std::vector<MapEvent> out;
  if (sequence < trimmed_through_) return std::nullopt;
  auto it = std::lower_bound(events_.begin(), events_.end(), sequence + 1,
                             [](const MapEvent& e, uint64_t s) { return e.sequence < s; });
  out.assign(it, events_.end());
  return out;
}

void Reconstruction::wait_idle() {
  if (!config_.mapping_thread) return;
  std::unique_lock lock(queue_mutex_);
  idle_cv_.wait(lock, [&] { return queue_.empty() && !mapping_keyframe_ && !adjusting_; });
}

ReconCounters Reconstruction::counters() const {
  std::lock_guard c(counters_mutex_);
  return counters_;
}

std::vector<MappingStats> Reconstruction::mapping_stats() const {
  std::lock_guard lock(publish_mutex_);
  return {stats_.begin(), stats_.end()};
}

std::expected<void, std::string> Reconstruction::save(const std::string& path, const KeyframeImages* images) const {
  ++map_wanted_;
  std::lock_guard lock(map_mutex_);
  --map_wanted_;
  return write_map(map_, path, images);
}

size_t Reconstruction::drop_pixels(const std::vector<KeyframeId>& ids) {
  ++map_wanted_;
  std::lock_guard lock(map_mutex_);
  --map_wanted_;
  size_t dropped = 0;
  for (KeyframeId id : ids) dropped += map_.drop_pixels(id) ? 1 : 0;
  if (dropped > 0) publish_locked();
  return dropped;
}

std::expected<void, std::string> Reconstruction::load(const std::string& path, const KeyframeImages* images) {
  auto m = read_map(path, images);   // parsed and checked whole before anything changes
  if (!m) return std::unexpected(m.error());
  ++map_wanted_;
  std::lock_guard lock(map_mutex_);
  --map_wanted_;
  // Sequences go on from the current map's, so that a reader's position stays meaningful;
  // keyframe ids never go back, so that no id names two keyframes.
  m->continue_after(std::max(map_.last_sequence(), m->last_sequence()));
  map_ = std::move(*m);
  next_keyframe_ = std::max(next_keyframe_.load(), map_.next_keyframe_id());
  map_.emit_reset();
  publish_locked();
  {
    // Keyframes tracked against the old map name its points: they go, waiting or still to
    // come (process() reads the generation before the snapshot, and the new snapshot is out
    // before the generation moves, so a keyframe tagged new was tracked on the new map).
    std::lock_guard q(queue_mutex_);
    std::lock_guard c(counters_mutex_);
    counters_.keyframes_dropped_by_load += queue_.size();
    queue_.clear();
    ++generation_;
  }
  {
    // Those are handled, as is any made before this point (the next is dropped when mapped).
    std::lock_guard pl(publish_mutex_);
    handled_through_ = next_keyframe_ - 1;
  }
  std::lock_guard c(counters_mutex_);
  counters_.keyframes = map_.keyframes().size();
  counters_.points = map_.points().size();
  return {};
}

}  // namespace pd::recon
