// The link's decoder on arbitrary bytes, as the sites meet them from the network: an
// envelope that parses is checked the way the sites check it (a frame decoded to pixels of
// the size it states, poses tested before use, clock exchanges refused when not causal, a
// model update applied or refused whole by a console's replica) and must survive encoding
// again. Nothing may crash, leak or read out of bounds.
#include <cstdint>
#include <cstdlib>
#include <set>
#include <vector>

#include "core/link/clock_sync.h"
#include "core/link/codec.h"
#include "core/link/frame_codec.h"
#include "core/site/model_sync.h"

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
  if (e->has_model_update()) {
    // As it comes (a delta onto nothing is refused), and as a snapshot, which reaches every check.
    pd::site::ModelReplica replica;
    (void)replica.apply(e->model_update());
    auto u = e->model_update();
    u.set_snapshot(true);
    if (replica.apply(u)) {
      const auto m = replica.model();
      if (!m) std::abort();
      for (const auto& t : m->mesh_triangles)
        for (uint32_t i : t)
          if (i >= m->mesh_vertices.size()) std::abort();
      for (const auto& k : m->keyframes)
        if (k.rgb.cols != k.intrinsics.width || k.rgb.rows != k.intrinsics.height) std::abort();
      // A delta removing what the snapshot brought applies onto it.
      pd::link::msg::ModelUpdate d;
      d.set_base_version(u.version());
      d.set_version(u.version() + 1);
      std::set<uint32_t> ids;
      for (const auto& f : u.keyframes_added()) ids.insert(f.sequence());
      for (uint32_t id : ids) d.add_keyframes_removed(id);
      if (!replica.apply(d) || !replica.model()->keyframes.empty()) std::abort();
    } else if (replica.model()) {
      std::abort();   // a refused snapshot onto nothing leaves nothing
    }
  }
  if (!decode(encode(*e))) std::abort();
  return 0;
}
