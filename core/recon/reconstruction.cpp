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

void Reconstruction::map_keyframe(Keyframe kf) {
  std::lock_guard lock(map_mutex_);
  MappingStats s = mapper_.add_keyframe(map_, std::move(kf));
  ++keyframes_since_global_;
  publish_locked();
  {
    std::lock_guard c(counters_mutex_);
    counters_.keyframes = map_.keyframes().size();
    counters_.points = map_.points().size();
    counters_.last_mapping_ms = s.ms;
  }
  std::lock_guard p(publish_mutex_);
  stats_.push_back(std::move(s));
}

void Reconstruction::mapping_loop(std::stop_token stop) {
  while (true) {
    Keyframe kf;
    {
      std::unique_lock lock(queue_mutex_);
      if (!queue_cv_.wait(lock, stop, [&] { return !queue_.empty(); })) return;
      kf = std::move(queue_.front());
      queue_.pop_front();
      busy_ = true;
    }
    map_keyframe(std::move(kf));
    bool waiting = false;
    {
      std::lock_guard lock(queue_mutex_);
      waiting = !queue_.empty();
    }
    // Nothing else to do: adjust everything, until the next keyframe comes.
    if (!waiting) adjust_globally([this, &stop] {
      std::lock_guard lock(queue_mutex_);
      return !queue_.empty() || stop.stop_requested();
    });
    {
      std::lock_guard lock(queue_mutex_);
      busy_ = false;
    }
    idle_cv_.notify_all();
  }
}

void Reconstruction::adjust_globally(std::function<bool()> stop) {
  std::lock_guard lock(map_mutex_);
  MappingStats s = mapper_.adjust_globally(map_, std::move(stop));
  keyframes_since_global_ = 0;
  publish_locked();
  {
    std::lock_guard c(counters_mutex_);
    counters_.points = map_.points().size();
    ++counters_.global_adjustments;
  }
  std::lock_guard p(publish_mutex_);
  global_stats_.push_back(std::move(s));
}

TrackResult Reconstruction::process(const cv::Mat& image, TimePoint capture_time, const geo::Pose& T_world_prior) {
  cv::Mat grey;
  if (image.channels() == 3)
    cv::cvtColor(image, grey, cv::COLOR_RGB2GRAY);
  else
    grey = image;
  const auto snap = snapshot();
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
  bool idle = true;
  if (config_.mapping_thread) {
    // A global adjustment in progress gives way; a keyframe still being mapped does not.
    std::lock_guard lock(queue_mutex_);
    idle = queue_.empty();
  }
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
      queue_.push_back(std::move(kf));
    }
    queue_cv_.notify_one();
  } else {
    map_keyframe(std::move(kf));
    if (keyframes_since_global_ >= config_.mapper.global_every) adjust_globally({});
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
  idle_cv_.wait(lock, [&] { return queue_.empty() && !busy_; });
}

ReconCounters Reconstruction::counters() const {
  std::lock_guard c(counters_mutex_);
  return counters_;
}

std::vector<MappingStats> Reconstruction::mapping_stats() const {
  std::lock_guard lock(publish_mutex_);
  return stats_;
}

std::expected<void, std::string> Reconstruction::save(const std::string& path) const {
  std::lock_guard lock(map_mutex_);
  return write_map(map_, path);
}

std::expected<void, std::string> Reconstruction::load(const std::string& path) {
  auto m = read_map(path);   // parsed and checked whole before anything changes
  if (!m) return std::unexpected(m.error());
  std::lock_guard lock(map_mutex_);
  // Sequences go on from the current map's, so that a reader's position stays meaningful.
  m->continue_after(std::max(map_.last_sequence(), m->last_sequence()));
  map_ = std::move(*m);
  next_keyframe_ = map_.next_keyframe_id();
  map_.emit_reset();
  publish_locked();
  std::lock_guard c(counters_mutex_);
  counters_.keyframes = map_.keyframes().size();
  counters_.points = map_.points().size();
  return {};
}

}  // namespace pd::recon
