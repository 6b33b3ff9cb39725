#include "core/site/remote_site.h"

#include <cmath>

#include <fmt/format.h>

#include "core/link/codec.h"
#include "core/link/frame_codec.h"

namespace pd::site {

RemoteSite::RemoteSite(Clock& clock, drivers::Arm& arm, drivers::Camera& camera, const geo::ArmKinematics& kin,
                       link::Transport& link, RemoteConfig config)
    : clock_(clock),
      arm_(arm),
      camera_(camera),
      kin_(kin),
      link_(link),
      config_(config),
      limiter_(config.limits, geo::Pose::Identity()),
      target_(geo::Pose::Identity()),
      publisher_(config.model) {}

std::expected<void, std::string> RemoteSite::start() {
  if (auto r = arm_.configure(); !r) return std::unexpected(r.error());
  if (auto r = arm_.activate(); !r) return std::unexpected(r.error());
  const auto s = arm_.state();
  const geo::Pose here = kin_.camera_pose(s.q);
  limiter_.reset(here);
  target_ = here;
  q_cmd_prev_ = s.q;
  qd_cmd_prev_.assign(s.q.size(), 0.0);
  {
    std::lock_guard lock(history_mutex_);
    history_.emplace_back(s.time, s.q);
  }
  last_command_time_ = clock_.now();
  return {};
}

void RemoteSite::take_commands() {
  for (auto& e : link_.receive()) {
    // A new operator session (a restarted console) numbers its commands from 1 again.
    if (e.has_hello() && e.session() != operator_session_) {
      operator_session_ = e.session();
      last_sequence_ = 0;
      await_operator_ = true;   // a new console starts from where the arm is
      model_resync_ = true;   // a new console holds no model
    }
    if (e.has_model_resync()) {
      ++counters_.model_resyncs;
      model_resync_ = true;
      continue;
    }
    if (!e.has_command()) continue;
    const auto& c = e.command();
    // A long silence then a low sequence number is a restarted operator site, not a replay.
    if (clock_.now() - last_command_time_ > config_.command_timeout) last_sequence_ = 0;
    if (c.sequence() <= last_sequence_) {
      ++counters_.stale_commands;
      continue;
    }
    const auto& m = c.desired_camera();
    if (!link::is_rigid_pose(m)) {
      // Never let a broken pose reach the limiter (its state would stay broken) or the arm.
      ++counters_.rejected_commands;
      set_error(fmt::format("command {}: desired pose is not a finite rigid pose", c.sequence()));
      continue;
    }
    last_sequence_ = c.sequence();
    ++counters_.commands;
    last_command_time_ = clock_.now();
    if (c.clutch() || !link_.peer_present()) continue;
    const geo::Pose desired = link::from_msg(m);
    // After power came on, the operator's pose may be anywhere: the arm follows once a
    // command is near where it is (the console re-anchors on the arm's reported pose).
    if (await_operator_) {
      const geo::Pose& here = limiter_.pose();
      if ((desired.translation() - here.translation()).norm() > kResumeDistance ||
          geo::rotation_angle(desired.linear(), here.linear()) > kResumeAngle) {
        ++counters_.commands_awaiting_operator;
        continue;
      }
      await_operator_ = false;
    }
    target_ = desired;
  }
}

void RemoteSite::control_tick(double dt) {
  take_commands();
  const TimePoint now = clock_.now();
  // First, so that a failing arm still reports its counters.
  if (now >= next_status_) {
    next_status_ = now + config_.status_period;
    send_status();
  }
  // The operator's connection dropped (its process died, the network went): stop at once,
  // where the arm is, and stay until it is back and commands again.
  if (!link_.peer_present()) {
    if (!holding_for_peer_) {
      ++counters_.peer_holds;
      limiter_.reset(limiter_.pose());
    }
    holding_for_peer_ = true;
    target_ = limiter_.pose();
  } else {
    holding_for_peer_ = false;
  }
  // A silent operator link means nobody is watching: stop where we are.
  if (now - last_command_time_ > config_.command_timeout) target_ = limiter_.pose();
  // No motor power (the pendant not yet activated): the arm is where the brakes keep it, and
  // the set-point must be exactly where it is, at rest, or the driver would engage on another
  // one the moment power comes and the arm would move. No inverse kinematics: its answer may
  // differ from the arm (a joint resting on its stop is outside the soft limits).
  const bool unpowered = !powered_ && !q_measured_.empty();
  std::optional<std::vector<double>> q;
  if (unpowered) {
    const geo::Pose here = kin_.camera_pose(q_measured_);
    limiter_.reset(here);
    target_ = here;
    q = q_measured_;
    q_cmd_prev_ = q_measured_;
    qd_cmd_prev_.assign(q_measured_.size(), 0.0);
    await_operator_ = true;   // when power comes, only a command near the arm moves it
  } else {
    const geo::Pose& pose = limiter_.step(target_, dt);
    q = kin_.solve(pose, q_cmd_prev_);
    // A solution far from the last command is another branch of the inverse kinematics (or
    // the limiter walked on while the pose was out of reach): never a step the arm may take.
    if (q) {
      double step = 0;
      for (size_t i = 0; i < q->size() && i < q_cmd_prev_.size(); ++i) step = std::max(step, std::abs((*q)[i] - q_cmd_prev_[i]));
      if (step > kMaxJointStep) q.reset();
    }
    if (!q) {
      ++counters_.ik_failures;
      q = q_cmd_prev_;
      // Stay where the arm is commanded: the limiter must not wander off beyond reach.
      limiter_.reset(kin_.camera_pose(q_cmd_prev_));
      target_ = limiter_.pose();
    }
  }
  drivers::ArmCommand cmd;
  cmd.time = now;
  cmd.q = *q;
  cmd.qd.resize(q->size());
  cmd.qdd.resize(q->size());
  for (size_t i = 0; i < q->size(); ++i) {
    cmd.qd[i] = dt > 0 ? ((*q)[i] - q_cmd_prev_[i]) / dt : 0.0;
    cmd.qdd[i] = dt > 0 ? (cmd.qd[i] - qd_cmd_prev_[i]) / dt : 0.0;
  }
  q_cmd_prev_ = cmd.q;
  qd_cmd_prev_ = cmd.qd;
  if (auto w = arm_.write(cmd); !w) {
    ++counters_.arm_errors;
    set_error(w.error());
  }
  auto s = arm_.cycle();
  if (!s) {
    ++counters_.arm_errors;
    set_error(s.error());
    return;
  }
  powered_ = s->powered;
  if (s->stale) return;   // no new measurement: nothing to record or report
  q_measured_ = s->q;
  {
    std::lock_guard lock(history_mutex_);
    history_.emplace_back(s->time, s->q);
    while (history_.size() > 2 && history_.front().first < now - std::chrono::seconds(1)) history_.pop_front();
  }

  if (now >= next_arm_state_) {
    next_arm_state_ = now + config_.arm_state_period;
    link::msg::Envelope e;
    auto* a = e.mutable_arm_state();
    a->set_time_ns(link::to_ns(s->time));
    for (double v : s->q) a->add_q(v);
    for (double v : s->qd) a->add_qd(v);
    a->set_lifecycle(s->lifecycle == drivers::ArmLifecycle::Active ? "active"
                     : s->lifecycle == drivers::ArmLifecycle::Fault ? "fault"
                                                                    : "idle");
    a->set_fault(s->fault);
    a->set_last_command_sequence(last_sequence_);
    a->set_powered(s->powered);
    *a->mutable_camera_pose() = link::to_msg(kin_.camera_pose(s->q));
    link_.send(std::move(e));
  }
}

void RemoteSite::send_status() {
  link::msg::Envelope e;
  auto* st = e.mutable_remote_status();
  st->set_time_ns(link::to_ns(clock_.now()));
  auto add = [&](const char* name, uint64_t v) {
    auto* c = st->add_counters();
    c->set_name(name);
    c->set_value(double(v));
  };
  const drivers::ArmCounters a = arm_.counters();
  add("arm.cycles", a.cycles);
  add("arm.missing_replies", a.missing_replies);
  add("arm.late_replies", a.late_replies);
  add("arm.bad_frames", a.bad_frames);
  add("arm.error_frames", a.error_frames);
  add("arm.watchdog_holds", a.watchdog_holds);
  add("arm.saturated_torques", a.saturated_torques);
  add("arm.limited_setpoints", a.limited_setpoints);
  add("arm.held_off_commands", a.held_off_commands);
  add("arm.rejected_commands", a.rejected_commands);
  drivers::CameraCounters c;
  RemoteCounters cam;
  {
    std::lock_guard lock(camera_counters_mutex_);
    c = camera_counters_;
    cam = camera_side_;
  }
  add("camera.frames", c.frames);
  add("camera.dropped", c.dropped);
  add("camera.bad_buffers", c.bad_buffers);
  add("camera.sequence_resets", c.sequence_resets);
  const RemoteCounters& r = counters_;
  add("remote.commands", r.commands);
  add("remote.stale_commands", r.stale_commands);
  add("remote.rejected_commands", r.rejected_commands);
  add("remote.ik_failures", r.ik_failures);
  add("remote.frames_sent", cam.frames_sent);
  add("remote.camera_errors", cam.camera_errors);
  add("remote.encode_errors", cam.encode_errors);
  add("remote.arm_errors", r.arm_errors);
  add("remote.peer_holds", r.peer_holds);
  add("remote.commands_awaiting_operator", r.commands_awaiting_operator);
  add("remote.model_updates", cam.model_updates);
  add("remote.model_resyncs", r.model_resyncs);
  st->set_last_error(last_error());
  link_.send(std::move(e));
}

std::optional<geo::Pose> RemoteSite::camera_pose_at(TimePoint t) const {
  std::lock_guard lock(history_mutex_);
  if (history_.empty()) return std::nullopt;
  if (t <= history_.front().first) return kin_.camera_pose(history_.front().second);
  for (size_t i = 1; i < history_.size(); ++i) {
    if (history_[i].first < t) continue;
    const auto& [t0, q0] = history_[i - 1];
    const auto& [t1, q1] = history_[i];
    const double s = t1 > t0 ? seconds(t - t0) / seconds(t1 - t0) : 1.0;
    std::vector<double> q(q0.size());
    for (size_t j = 0; j < q.size(); ++j) q[j] = q0[j] + s * (q1[j] - q0[j]);
    return kin_.camera_pose(q);
  }
  return kin_.camera_pose(history_.back().second);
}

void RemoteSite::camera_tick() {
  auto f = camera_.next(std::chrono::milliseconds(0));
  {
    std::lock_guard lock(camera_counters_mutex_);
    camera_counters_ = camera_.counters();
    camera_side_.frames_sent = counters_.frames_sent;
    camera_side_.camera_errors = counters_.camera_errors;
    camera_side_.encode_errors = counters_.encode_errors;
    camera_side_.model_updates = counters_.model_updates;
    camera_side_.model_snapshots = counters_.model_snapshots;
  }
  if (!f) {
    ++counters_.camera_errors;
    set_error(f.error());
    return;
  }
  if (!*f) return;
  const drivers::Frame& frame = **f;
  const auto pose = camera_pose_at(frame.capture_time - config_.camera_latency);
  if (!pose) return;
  send_frame(frame, *pose);
  // After the frame is on its way: the reconstruction takes milliseconds the video must not wait.
  if (observer_) observer_(frame, *pose);
}

void RemoteSite::send_frame(const drivers::Frame& frame, const geo::Pose& pose) {
  link::msg::Envelope e;
  auto* m = e.mutable_frame();
  m->set_sequence(frame.sequence);
  m->set_camera_id(frame.camera_id);
  m->set_capture_time_ns(link::to_ns(frame.capture_time));
  *m->mutable_camera_pose() = link::to_msg(pose);
  *m->mutable_intrinsics() = link::to_msg(config_.camera);
  if (auto r = link::set_frame_pixels(*m, frame.image.pixels, frame.image.width, frame.image.height,
                                      frame.image.channels == 3 ? config_.jpeg_quality : 0);
      !r) {
    ++counters_.encode_errors;
    set_error(r.error());
    return;
  }
  link_.send(std::move(e));
  ++counters_.frames_sent;
}

void RemoteSite::publish_model(const ModelContent& now) {
  // Every connection starts from a snapshot: whatever was sent before may not have arrived.
  const uint64_t epoch = link_.link_epoch();
  if (model_resync_.exchange(false) || epoch != model_epoch_) {
    publisher_.reset();
    model_epoch_ = epoch;
  }
  if (!link_.peer_present() || clock_.now() < next_model_) return;
  auto u = publisher_.update(now);
  if (!u) return;
  next_model_ = clock_.now() + config_.model_period;
  ++counters_.model_updates;
  if (u->snapshot()) ++counters_.model_snapshots;
  link::msg::Envelope e;
  *e.mutable_model_update() = std::move(*u);
  link_.send(std::move(e));
}

void RemoteSite::set_error(std::string e) {
  std::lock_guard lock(error_mutex_);
  last_error_ = std::move(e);
}

std::string RemoteSite::last_error() const {
  std::lock_guard lock(error_mutex_);
  return last_error_;
}

void RemoteSite::stop() { (void)arm_.deactivate(); }

}  // namespace pd::site
