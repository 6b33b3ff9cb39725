#include "core/site/operator_site.h"

#include <cmath>
#include <cstring>

#include <fmt/format.h>

#include "core/link/codec.h"

namespace pd::site {

OperatorSite::OperatorSite(Clock& clock, drivers::MasterDevice& master, link::Transport& link,
                           teleop::TeleopConfig teleop, const geo::Pose& initial_camera)
    : clock_(clock), master_(master), link_(link), teleop_(teleop, initial_camera) {}

void OperatorSite::master_tick() {
  for (int i = 0; i < 16; ++i) {   // bounded: never spin on a device that floods
    auto s = master_.read(std::chrono::milliseconds(0));
    if (!s) {
      ++counters_.master_errors;
      last_error_ = s.error();
      continue;
    }
    if (!*s) return;
    ++counters_.master_samples;
    // Until the master is homed its angles mean nothing, and a faulted encoder's counts
    // neither: keep it clutched.
    clutched_ = (*s)->button1 || !(*s)->homed || (*s)->in_inkwell || (*s)->device_fault;
    teleop_.update(geo::phantom_fk((*s)->joints), clutched_);
    last_master_time_ = (*s)->time;
  }
}

void OperatorSite::send_command() {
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
  for (auto& e : link_.receive()) {
    if (!e.has_frame()) continue;
    const auto& f = e.frame();
    const geo::CameraIntrinsics k = link::from_msg(f.intrinsics());
    const size_t expected = static_cast<size_t>(k.width) * k.height * 3;
    const bool intrinsics_ok = std::isfinite(k.fx) && std::isfinite(k.fy) && k.fx > 0 && k.fy > 0 &&
                               std::isfinite(k.cx) && std::isfinite(k.cy) && std::abs(k.k1) < 10 &&
                               std::abs(k.k2) < 10 && std::abs(k.k3) < 10 && std::abs(k.p1) < 1 && std::abs(k.p2) < 1;
    if (f.encoding() != link::msg::CameraFrame::RAW_RGB8 || k.width <= 0 || k.height <= 0 || k.width > 8192 ||
        k.height > 8192 || f.data().size() != expected || !intrinsics_ok) {
      ++counters_.frames_rejected;
      last_error_ = fmt::format("frame {}: {} bytes for {}x{} RGB, encoding {}{}", f.sequence(), f.data().size(),
                                k.width, k.height, static_cast<int>(f.encoding()),
                                intrinsics_ok ? "" : ", implausible intrinsics");
      continue;
    }
    // Newer means captured later: a restarted camera starts its sequence again.
    if (newest_ && link::from_ns(f.capture_time_ns()) <= newest_->capture_time) {
      ++counters_.stale_frames;
      continue;
    }
    predict::ReceivedFrame r;
    r.rgb.create(k.height, k.width, CV_8UC3);
    std::memcpy(r.rgb.data, f.data().data(), expected);
    r.intrinsics = k;
    r.T_world_camera = link::from_msg(f.camera_pose());
    r.capture_time = link::from_ns(f.capture_time_ns());
    r.sequence = f.sequence();
    newest_ = std::move(r);
    ++counters_.frames_received;
  }
}

}  // namespace pd::site
