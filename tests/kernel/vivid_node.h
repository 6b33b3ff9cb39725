#pragma once
// vivid's video capture node in the QEMU guest (its number depends on the other video
// devices the kernel made first), or empty when there is none.
#include <string>

#include "drivers/v4l2/v4l2_source.h"

namespace pd::test {

inline std::string vivid_capture_node() {
  for (int i = 0; i < 16; ++i) {
    const std::string p = "/dev/video" + std::to_string(i);
    auto info = drivers::query_v4l2(p);
    if (info && info->driver == "vivid" && info->capture && info->streaming) return p;
  }
  return {};
}

}  // namespace pd::test
