#pragma once
// A camera that survives unplugging: when its source fails (ENODEV, POLLERR|POLLHUP) the
// connection closes it, says "disconnected" once, and reopens it through its opener every
// `retry` until the device is back (V4L2: matched by its /dev/v4l/by-id name, which survives
// replugging while /dev/videoN may not). The frames after a reopen start a new sequence;
// CameraDriver counts that as a reset, not as drops.
#include <functional>
#include <memory>

#include "drivers/camera/frame_source.h"

namespace pd::drivers {

enum class CameraLinkState { searching, connected, disconnected };

struct CameraConnectionCounters {
  uint64_t connects = 0;
  uint64_t disconnects = 0;
  uint64_t open_failures = 0;
};

class CameraConnection final : public FrameSource {
 public:
  using Opener = std::function<std::expected<std::unique_ptr<FrameSource>, std::string>()>;
  CameraConnection(Opener opener, std::string name, Clock& clock, Duration retry = std::chrono::milliseconds(500));
  std::expected<std::optional<FrameBuffer>, std::string> dequeue(std::chrono::milliseconds timeout) override;
  std::string name() const override { return name_; }
  CameraLinkState state() const { return state_; }
  const CameraConnectionCounters& counters() const { return counters_; }
  const std::string& last_error() const { return last_error_; }

 private:
  Opener opener_;
  std::string name_;
  Clock& clock_;
  Duration retry_;
  std::unique_ptr<FrameSource> source_;
  CameraLinkState state_ = CameraLinkState::searching;
  TimePoint next_try_{};
  CameraConnectionCounters counters_;
  std::string last_error_;
};

}  // namespace pd::drivers
