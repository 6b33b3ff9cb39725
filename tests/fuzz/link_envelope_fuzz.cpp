// The link's decoder on arbitrary bytes, as the sites meet them from the network: an
// envelope that parses is checked the way the sites check it (a frame decoded to pixels of
// the size it states, poses tested before use, clock exchanges refused when not causal) and
// must survive encoding again. Nothing may crash, leak or read out of bounds.
#include <cstdint>
#include <cstdlib>
#include <vector>

#include "core/link/clock_sync.h"
#include "core/link/codec.h"
#include "core/link/frame_codec.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace pd::link;
  const auto e = decode({reinterpret_cast<const char*>(data), size});
  if (!e) return 0;
  if (e->has_frame()) {
    std::vector<uint8_t> rgb;
    if (frame_pixels(e->frame(), rgb)) {
      const size_t want = size_t{e->frame().intrinsics().width()} * e->frame().intrinsics().height() * 3;
      if (rgb.size() != want) std::abort();
    }
    if (is_rigid_pose(e->frame().camera_pose())) (void)from_msg(e->frame().camera_pose());
    (void)from_msg(e->frame().intrinsics());
  }
  if (e->has_command() && is_rigid_pose(e->command().desired_camera())) {
    const auto p = from_msg(e->command().desired_camera());
    if (!p.matrix().allFinite()) std::abort();
  }
  if (e->has_time_reply()) {
    ClockSync sync;
    const auto& r = e->time_reply();
    const int64_t t4 = r.t1_ns() < INT64_MAX - 1000 ? r.t1_ns() + 1000 : r.t1_ns();
    const TimeExchange x{r.t1_ns(), r.t2_ns(), r.t3_ns(), t4};
    if (sync.add(x) && (!sync.estimate() || sync.estimate()->rtt_min_ns < 0)) std::abort();
  }
  if (!decode(encode(*e))) std::abort();
  return 0;
}
