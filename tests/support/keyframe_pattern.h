#pragma once
// A keyframe whose every pixel and number follow from its id, so that a test can tell an
// intact reload from a damaged one without keeping the original.
#include <opencv2/core.hpp>

#include "core/store/keyframe_store.h"

namespace pd::test {

inline store::StoredKeyframe patterned_keyframe(uint32_t id, int width = 160, int height = 120) {
  store::StoredKeyframe k;
  k.id = id;
  k.capture_ns = 1'000'000'000ll * id + 17;
  k.camera = geo::CameraIntrinsics::elbow_camera(width, height);
  k.T_world_camera = geo::Pose::Identity();
  k.T_world_camera.translation() = geo::Vec3(0.01 * id, -0.02 * id, 0.5);
  k.rgb.create(height, width, CV_8UC3);
  cv::theRNG().state = 0x9E3779B97F4A7C15ull ^ id;
  cv::randu(k.rgb, cv::Scalar::all(0), cv::Scalar::all(256));
  return k;
}

}  // namespace pd::test
