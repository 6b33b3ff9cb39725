#pragma once
// A FrameSource that hands out the buffers a test puts in it, oldest first.
#include <vector>

#include "drivers/camera/frame_source.h"

namespace pd::test {

class QueueSource final : public drivers::FrameSource {
 public:
  std::vector<drivers::FrameBuffer> buffers;
  std::expected<std::optional<drivers::FrameBuffer>, std::string> dequeue(std::chrono::milliseconds) override {
    if (buffers.empty()) return std::optional<drivers::FrameBuffer>{};
    drivers::FrameBuffer b = std::move(buffers.front());
    buffers.erase(buffers.begin());
    return std::optional<drivers::FrameBuffer>{std::move(b)};
  }
  std::string name() const override { return "queue"; }
};

}  // namespace pd::test
