#include "drivers/camera/camera_connection.h"

#include <fmt/format.h>

namespace pd::drivers {

CameraConnection::CameraConnection(Opener opener, std::string name, Clock& clock, Duration retry)
    : opener_(std::move(opener)), name_(std::move(name)), clock_(clock), retry_(retry), next_try_(clock.now()) {}

std::expected<std::optional<FrameBuffer>, std::string> CameraConnection::dequeue(std::chrono::milliseconds timeout) {
  if (!source_ && clock_.now() >= next_try_) {
    next_try_ = clock_.now() + retry_;
    auto s = opener_();
    if (s) {
      source_ = std::move(*s);
      state_ = CameraLinkState::connected;
      ++counters_.connects;
    } else {
      ++counters_.open_failures;
      last_error_ = s.error();
    }
  }
  if (!source_) {
    clock_.sleep_for(std::min<Duration>(timeout, std::max<Duration>(Duration::zero(), next_try_ - clock_.now())));
    return std::optional<FrameBuffer>{};
  }
  auto r = source_->dequeue(timeout);
  if (r) return r;
  source_.reset();
  state_ = CameraLinkState::disconnected;
  ++counters_.disconnects;
  next_try_ = clock_.now() + retry_;
  last_error_ = fmt::format("{}: disconnected: {}", name_, r.error());
  return std::unexpected(last_error_);
}

}  // namespace pd::drivers
