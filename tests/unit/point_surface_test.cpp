// Structure warp's surface from map points alone: points on a tabletop with a raised block,
// triangulated in a view of them: the triangles lie on the table or on the block, hardly any
// bridge the block's edge, and points behind the camera or outside the view are left out.
#include <gtest/gtest.h>

#include <random>

#include "core/predict/point_surface.h"

namespace pd::predict {
namespace {

TEST(PointSurface, HugsTheSceneAndDoesNotBridgeDepthJumps) {
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> u(-0.3, 0.3);
  std::vector<geo::Vec3> pts;
  // A table at z = 0 and a 10 x 10 cm block 8 cm high at the centre.
  auto block = [](double x, double y) { return std::abs(x) < 0.05 && std::abs(y) < 0.05; };
  for (int i = 0; i < 1500; ++i) {
    const double x = u(rng), y = u(rng);
    pts.emplace_back(x, y, block(x, y) ? 0.08 : 0.0);
  }
  pts.emplace_back(0.0, 0.0, 2.0);    // behind the camera
  pts.emplace_back(3.0, 0.0, 0.0);    // far outside the view
  const geo::Pose cam = geo::look_at({0.0, -0.05, 0.5}, {0.0, 0.0, 0.0}, {0.0, -1.0, 0.0});
  const auto camera = geo::CameraIntrinsics::elbow_camera(640, 480);
  const PointSurface s = triangulate_in_view(pts, cam, camera);
  ASSERT_GT(s.triangles.size(), 1000u);
  EXPECT_LE(s.vertices.size(), 1500u);
  int on_block = 0, on_table = 0, bridging = 0;
  for (const auto& t : s.triangles) {
    int high = 0;
    for (uint32_t v : t) high += s.vertices[v].z() > 0.04f;
    on_block += high == 3;
    on_table += high == 0;
    bridging += high == 1 || high == 2;
  }
  EXPECT_GT(on_block, 10);
  EXPECT_GT(on_table, 900);
  // Points alone cannot place the step exactly: a few narrow ramps along its foot remain, but
  // no sheet across it (without the edge-on and depth tests, about 70 triangles bridge it).
  EXPECT_LT(bridging, static_cast<int>(s.triangles.size() / 100)) << bridging << " triangles across the block's 8 cm step";
  for (const auto& t : s.triangles)
    for (uint32_t v : t) EXPECT_LT(s.vertices[v].norm(), 1.0f);
  EXPECT_TRUE(triangulate_in_view({}, cam, camera).triangles.empty());
}

}  // namespace
}  // namespace pd::predict
