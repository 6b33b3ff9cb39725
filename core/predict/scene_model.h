#pragma once
// The model as the operator site's views take it: the map's points, the carved mesh and the
// keyframes with their images. Immutable once made (shared by the views and the HUD); the
// site replaces it whole when an update arrives.
#include <array>
#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "core/predict/model_renderer.h"
#include "drivers/clock.h"

namespace pd::predict {

struct SceneModel {
  uint64_t version = 0;            // the remote's model version it is
  std::vector<geo::Vec3> points;   // world frame
  uint64_t mesh_version = 0;       // changes when the mesh does (the renderers re-upload it)
  std::vector<Eigen::Vector3f> mesh_vertices;
  std::vector<std::array<uint32_t, 3>> mesh_triangles;   // indices into mesh_vertices, facing free space
  std::vector<ModelKeyframe> keyframes;                  // T_world_camera refined by the remote's mapping
  std::vector<TimePoint> keyframe_capture_times;         // the remote's clock, one per keyframe
  uint64_t keyframes_version = 0;  // changes when a keyframe is added, moved or removed
};

}  // namespace pd::predict
