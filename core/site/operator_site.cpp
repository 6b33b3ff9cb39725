#include "core/site/operator_site.h"

#include <algorithm>
#include <cmath>
#include <cstring>

#include <fmt/format.h>

#include "core/link/codec.h"
#include "core/link/frame_codec.h"

namespace pd::site {

OperatorSite::OperatorSite(Clock& clock, drivers::MasterDevice& master, link::Transport& link,
                           teleop::TeleopConfig teleop, const geo::Pose& initial_camera)
    : clock_(clock), master_(master), link_(link), teleop_(teleop, initial_camera) {}

void OperatorSite::master_tick() {
  const TimePoint now = clock_.now();
  for (int i = 0; i < 16; ++i) {   // bounded: never spin on a device that floods
    auto s = master_.read(std::chrono::milliseconds(0));
    if (!s) {
      // A bad report or the device gone: hold the camera until good samples come again.
      ++counters_.master_errors;
      last_error_ = s.error();
      clutched_ = true;
      rate_.setZero();
      continue;
    }
    if (!*s) break;
    const drivers::MasterState& m = **s;
    ++counters_.master_samples;
    if (m.epoch != epoch_) {
      // A new connection: the hand may have moved while the device was away. Re-anchoring
      // on this sample makes the camera continue from where it is, without a jump.
      if (epoch_ != 0) ++counters_.master_reconnects;
      epoch_ = m.epoch;
      teleop_.disengage();
    }
    if (m.lost_before > kMaxContinuousGap) {
      // The device stalled while the hand moved on: what follows is not continuous either.
      ++counters_.master_reanchors;
      teleop_.disengage();
    }
    // Until the master is homed its angles mean nothing, and a faulted encoder's counts
    // neither: keep it clutched.
    clutched_ = m.clutch || !m.homed || m.in_inkwell || m.device_fault || console_clutch_;
    if (m.button2 && !(buttons_ & 2)) ++button2_presses_;
    buttons_ = m.buttons;
    if (m.control == drivers::MasterControl::position) {
      teleop_.update(geo::Pose(m.stylus), clutched_);
    } else {
      rate_ = m.rate;
      rate_time_ = m.rate_time;
    }
    last_master_time_ = m.time;
  }
  if (master_.control() == drivers::MasterControl::rate) {
    // Rate masters report only when something changes; a deflection that is not refreshed
    // (a stalled or unplugged device) must not keep the camera moving.
    const bool stale = now - rate_time_ > kRateStaleAfter;
    const double dt = last_tick_ ? std::min(seconds(now - *last_tick_), 0.05) : 0.0;
    teleop_.update_rate(stale ? Eigen::Matrix<double, 6, 1>::Zero() : rate_, clutched_ || console_clutch_, dt);
  }
  last_tick_ = now;
}

void OperatorSite::send_command() {
  // Without the remote, commands would only queue up and play back later; and until the
  // remote has said where the arm is, there is nothing to command relative to.
  const bool up = link_.peer_present();
  // Down, or down and up again since (however briefly): the arm may be elsewhere now.
  if (anchored_ && (!up || link_.link_epoch() != anchor_epoch_)) {
    anchored_ = false;
    ++counters_.link_losses;
  }
  if (!up || !anchored_) {
    ++counters_.commands_held;
    return;
  }
  link::msg::Envelope e;
  auto* c = e.mutable_command();
  c->set_sequence(++sequence_);
  *c->mutable_desired_camera() = link::to_msg(teleop_.desired());
  c->set_clutch(clutched_);
  c->set_master_time_ns(link::to_ns(last_master_time_));
  link_.send(std::move(e));
  ++counters_.commands_sent;
}

void OperatorSite::receive() {
  take_messages();
  decode_frames();
  publish_frames();
}

void OperatorSite::take_messages() {
  for (auto& e : link_.receive()) {
    // A restarted remote: its clock and its camera's numbering start again.
    if (e.has_hello_reply() && e.session() != remote_session_) {
      if (remote_session_ != 0) {
        newest_.reset();
        std::lock_guard lock(model_mutex_);
        clear_model_ = true;   // a restarted remote sends its model afresh
        pending_model_.clear();
      }
      remote_session_ = e.session();
    }
    if (e.has_model_update()) {
      std::lock_guard lock(model_mutex_);
      pending_model_.push_back(std::move(*e.mutable_model_update()));
      continue;
    }
    if (e.has_remote_status()) {
      RemoteReport r;
      r.received = clock_.now();
      for (const auto& c : e.remote_status().counters()) {
        const std::string& n = c.name();
        const bool ours = n.starts_with("arm.") || n.starts_with("camera.") || n.starts_with("remote.");
        if (!ours || n.size() > RemoteReport::kMaxName || !std::isfinite(c.value()) ||
            r.counters.size() >= RemoteReport::kMaxCounters) {
          ++counters_.bad_remote_counters;
          continue;
        }
        r.counters.emplace_back(n, c.value());
      }
      r.last_error = e.remote_status().last_error().substr(0, 512);
      remote_report_ = std::move(r);
      continue;
    }
    if (e.has_arm_state()) {
      arm_report_ = ArmReport{clock_.now(), e.arm_state().lifecycle(), e.arm_state().fault(), e.arm_state().powered()};
    }
    // Without motor power the arm cannot follow: hold, and start again from where it is
    // once power comes (the remote follows only commands near the arm then).
    if (e.has_arm_state() && !e.arm_state().powered() && anchored_) {
      anchored_ = false;
      ++counters_.power_waits;
    }
    if (e.has_arm_state() && !anchored_ && e.arm_state().powered() && e.arm_state().has_camera_pose() &&
        link::is_rigid_pose(e.arm_state().camera_pose()) && link_.peer_present()) {
      teleop_.reset(link::from_msg(e.arm_state().camera_pose()));
      anchored_ = true;
      anchor_epoch_ = link_.link_epoch();
    }
    if (!e.has_frame()) continue;
    std::lock_guard lock(frames_mutex_);
    queued_frames_.emplace_back(remote_session_, std::move(e));
  }
}

void OperatorSite::decode_frames() {
  std::vector<std::pair<uint64_t, link::msg::Envelope>> queued;
  {
    std::lock_guard lock(frames_mutex_);
    queued.swap(queued_frames_);
  }
  std::vector<DecodedFrame> decoded;
  for (auto& [session, e] : queued) {
    const auto& f = e.frame();
    DecodedFrame d{session, std::nullopt, {}};
    const geo::CameraIntrinsics k = link::from_msg(f.intrinsics());
    if (!link::is_plausible_camera(k)) {
      d.error = fmt::format("frame {}: implausible intrinsics", f.sequence());
    } else if (auto px = link::frame_pixels(f, pixels_); !px) {
      d.error = px.error();
    } else {
      predict::ReceivedFrame r;
      r.rgb.create(k.height, k.width, CV_8UC3);
      std::memcpy(r.rgb.data, pixels_.data(), pixels_.size());
      r.intrinsics = k;
      r.T_world_camera = link::from_msg(f.camera_pose());
      r.capture_time = link::from_ns(f.capture_time_ns());
      r.sequence = f.sequence();
      d.frame = std::move(r);
    }
    decoded.push_back(std::move(d));
  }
  std::lock_guard lock(frames_mutex_);
  for (auto& d : decoded) decoded_frames_.push_back(std::move(d));
}

void OperatorSite::publish_frames() {
  std::vector<DecodedFrame> decoded;
  {
    std::lock_guard lock(frames_mutex_);
    decoded.swap(decoded_frames_);
  }
  for (auto& d : decoded) {
    if (d.session != 0 && d.session != remote_session_) {   // from before the remote restarted
      ++counters_.stale_frames;
      continue;
    }
    if (!d.frame) {
      ++counters_.frames_rejected;
      last_error_ = std::move(d.error);
      continue;
    }
    // Newer means captured later: a restarted camera starts its sequence again.
    if (newest_ && d.frame->capture_time <= newest_->capture_time) {
      ++counters_.stale_frames;
      continue;
    }
    // The link's clock estimate is read here, under the caller's lock, as the link wants.
    if (const auto local = link_.peer_to_local_ns(link::to_ns(d.frame->capture_time)))
      d.frame->local_capture_time = link::from_ns(*local);
    frame_poses_.emplace_back(d.frame->capture_time, d.frame->T_world_camera);
    if (frame_poses_.size() > 1024) frame_poses_.erase(frame_poses_.begin());   // nobody takes them
    newest_ = std::move(d.frame);
    ++counters_.frames_received;
  }
}

void OperatorSite::apply_model_updates() {
  std::lock_guard lock(model_mutex_);
  if (clear_model_) {
    replica_.clear();
    clear_model_ = false;
  }
  bool failed = false;
  for (const auto& u : pending_model_) {
    if (auto r = replica_.apply(u); r) {
      ++counters_.model_updates;
    } else {
      model_error_ = r.error();
      failed = true;
    }
  }
  pending_model_.clear();
  counters_.model_refused = replica_.counters().refused;
  // Not following: ask for a snapshot at once after a refused update; otherwise (this
  // connection's own snapshot lost) once it has had time to come. Then again every while.
  const TimePoint now = clock_.now();
  if (!replica_.resync_due() || !link_.peer_present()) {
    unsynced_since_.reset();
    return;
  }
  if (!unsynced_since_) unsynced_since_ = now;
  if (!failed && now - *unsynced_since_ < kResyncRetry) return;
  if (last_resync_ && now - *last_resync_ < kResyncRetry) return;
  link::msg::Envelope req;
  req.mutable_model_resync()->set_have_version(replica_.version());
  req.mutable_model_resync()->set_reason(model_error_.empty() ? "no snapshot came" : model_error_);
  link_.send(std::move(req));
  last_resync_ = now;
  ++counters_.model_resyncs;
}

std::shared_ptr<const predict::SceneModel> OperatorSite::model() const {
  std::lock_guard lock(model_mutex_);
  return replica_.model();
}

ModelReplicaCounters OperatorSite::model_counters() const {
  std::lock_guard lock(model_mutex_);
  return replica_.counters();
}

std::string OperatorSite::model_error() const {
  std::lock_guard lock(model_mutex_);
  return model_error_;
}

}  // namespace pd::site
