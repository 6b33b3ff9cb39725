#pragma once
// Serialization of link messages and conversions between them and the core's value types.
#include <expected>
#include <string>

#include "core/geometry/camera_model.h"
#include "core/geometry/pose.h"
#include "core/link/messages.pb.h"
#include "drivers/clock.h"

namespace pd::link {

// 2: ArmState carries the camera pose the console anchors teleop on (a console of 2 would wait
// forever for it from a remote of 1, so the two must refuse each other).
// 3: ArmState says whether the motors are powered, and a console commands only a powered arm
// (a console of 3 would wait forever on a remote of 2, which never says so).
constexpr uint32_t kSchemaVersion = 3;

std::string encode(const msg::Envelope& e);
// Refuses bytes that do not parse and envelopes of another schema version, saying which.
std::expected<msg::Envelope, std::string> decode(std::string_view bytes);

// Finite, with a unit quaternion: what a site may act on (a broken pose must never reach a
// limiter or the arm).
bool is_rigid_pose(const msg::Pose& m);
// Finite focal lengths and centre, distortion within what any real lens has: what a site may
// project with.
bool is_plausible_camera(const geo::CameraIntrinsics& k);
msg::Pose to_msg(const geo::Pose& p);
geo::Pose from_msg(const msg::Pose& m);
msg::Intrinsics to_msg(const geo::CameraIntrinsics& c);
geo::CameraIntrinsics from_msg(const msg::Intrinsics& m);
int64_t to_ns(TimePoint t);
TimePoint from_ns(int64_t ns);

}  // namespace pd::link
