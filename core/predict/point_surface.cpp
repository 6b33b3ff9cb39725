#include "core/predict/point_surface.h"

#include <algorithm>
#include <cmath>
#include <map>

#include <opencv2/imgproc.hpp>

namespace pd::predict {

PointSurface triangulate_in_view(const std::vector<geo::Vec3>& points, const geo::Pose& T_world_camera,
                                 const geo::CameraIntrinsics& camera, const PointSurfaceConfig& config) {
  PointSurface out;
  const geo::Pose T_camera_world = T_world_camera.inverse();
  const Eigen::Vector3f eye = T_world_camera.translation().cast<float>();
  // Points in front and inside the image; one per quarter pixel.
  cv::Subdiv2D subdiv(cv::Rect(-2, -2, camera.width + 4, camera.height + 4));
  std::map<std::pair<float, float>, uint32_t> at;   // image position -> vertex
  std::vector<double> depth;
  for (const auto& X : points) {
    const geo::Vec3 Xc = T_camera_world * X;
    const auto px = geo::project(camera, Xc);
    if (!px || Xc.z() <= 0.02 || px->x() < 0 || px->y() < 0 || px->x() > camera.width - 1 || px->y() > camera.height - 1)
      continue;
    const cv::Point2f p(std::round(static_cast<float>(px->x()) * 4) / 4, std::round(static_cast<float>(px->y()) * 4) / 4);
    if (!at.emplace(std::pair{p.x, p.y}, static_cast<uint32_t>(out.vertices.size())).second) continue;
    out.vertices.push_back(X.cast<float>());
    depth.push_back(Xc.z());
    subdiv.insert(p);
  }
  if (out.vertices.size() < 3) return out;
  std::vector<cv::Vec6f> tris;
  subdiv.getTriangleList(tris);
  for (const auto& t : tris) {
    std::array<uint32_t, 3> v{};
    bool ours = true;   // not a triangle on Subdiv2D's own outer vertices
    for (int k = 0; k < 3 && ours; ++k) {
      const auto it = at.find({t[2 * k], t[2 * k + 1]});
      ours = it != at.end();
      if (ours) v[static_cast<size_t>(k)] = it->second;
    }
    if (!ours) continue;
    bool keep = true;
    for (int k = 0; k < 3 && keep; ++k) {
      const auto a = static_cast<size_t>(v[k]), b = static_cast<size_t>(v[(k + 1) % 3]);
      keep = (out.vertices[a] - out.vertices[b]).norm() <= config.max_edge_m &&
             std::max(depth[a], depth[b]) <= config.max_depth_ratio * std::min(depth[a], depth[b]);
    }
    // A triangle seen almost edge-on from the camera spans a depth jump (or is a surface
    // this view barely samples): either way it would smear the frame over it.
    if (keep) {
      const Eigen::Vector3f a = out.vertices[v[0]], b = out.vertices[v[1]], c = out.vertices[v[2]];
      const Eigen::Vector3f n = (b - a).cross(c - a).normalized();
      const Eigen::Vector3f ray = ((a + b + c) / 3.0f - eye).normalized();
      keep = std::abs(n.dot(ray)) >= config.min_facing_cos;
    }
    if (keep) out.triangles.push_back(v);
  }
  return out;
}

}  // namespace pd::predict
