// Writes chessboard views rendered through the elbow camera's lens (known intrinsics and
// distortion) as PNG files, and a file of arm/board pose pairs for a known camera mount, for
// the pd-diag camera tests:   make_chessboards DIR
#include <cstdio>
#include <filesystem>
#include <numbers>
#include <random>

#include <fmt/format.h>
#include <opencv2/imgcodecs.hpp>

#include "mocks/camera/chessboard_view.h"

int main(int argc, char** argv) {
  using namespace pd;
  if (argc != 2) return std::fprintf(stderr, "usage: make_chessboards DIR\n"), 2;
  const std::filesystem::path dir = argv[1];
  std::filesystem::create_directories(dir);
  const double d = std::numbers::pi / 180.0;
  const auto cam = geo::CameraIntrinsics::elbow_camera(640, 480);
  const double tilts[][3] = {{0, 0, 0.42}, {25, 0, 0.44}, {-25, 0, 0.42}, {0, 25, 0.44}, {0, -25, 0.42}, {20, 20, 0.44}};
  int k = 0;
  for (const auto& t : tilts) {
    const geo::Mat3 R = geo::rot_x(t[0] * d) * geo::rot_y(t[1] * d);
    const geo::Pose T = geo::make_pose(R, geo::Vec3(0, 0, t[2]) - R * geo::Vec3(0.1, 0.0625, 0));
    cv::imwrite((dir / fmt::format("board_{}.png", k)).string(), mocks::render_chessboard(cam, T, {9, 6, 0.025, 1}, 1.0, k + 1));
    ++k;
  }
  // Pose pairs for T_elbow_camera = t (0.03, -0.05, 0.12), rotation vector (0.1, -1.6, 0.05).
  const geo::Pose T_ec = geo::make_pose(geo::exp_rotation({0.1, -1.6, 0.05}), {0.03, -0.05, 0.12});
  const geo::Pose T_bb = geo::make_pose(geo::rot_y(10 * d), {0.6, 0.1, 0.2});
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> a(-0.5, 0.5), p(-0.1, 0.1);
  std::FILE* f = std::fopen((dir / "pairs.txt").c_str(), "w");
  std::fprintf(f, "# arm x y z rx ry rz   board x y z rx ry rz\n");
  for (int i = 0; i < 10; ++i) {
    const geo::Pose T_be = geo::make_pose(geo::exp_rotation({a(rng), a(rng), a(rng)}), {0.2 + p(rng), p(rng), 0.4 + p(rng)});
    const geo::Pose T_cb = (T_be * T_ec).inverse() * T_bb;
    const geo::Vec3 w1 = geo::log_rotation(T_be.linear()), w2 = geo::log_rotation(T_cb.linear());
    std::fprintf(f, "%.9f %.9f %.9f %.9f %.9f %.9f  %.9f %.9f %.9f %.9f %.9f %.9f\n", T_be.translation().x(),
                 T_be.translation().y(), T_be.translation().z(), w1.x(), w1.y(), w1.z(), T_cb.translation().x(),
                 T_cb.translation().y(), T_cb.translation().z(), w2.x(), w2.y(), w2.z());
  }
  std::fclose(f);
  return 0;
}
