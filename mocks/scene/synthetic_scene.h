#pragma once
// The synthetic scene the mock camera sees: a work bench with textured circuit-board panels
// at different heights, raised components on them, and four letter targets A-D. Real depth
// variation, so a plane warp is visibly imperfect. World frame: z up, bench top at z = 0.
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "core/geometry/pose.h"

namespace pd::mocks {

// An axis-aligned box: its top face shows `top_texture` stretched over it, its sides
// `side_texture` at `side_texels_per_m`.
struct SceneBox {
  geo::Vec3 min, max;
  int top_texture = 0;
  int side_texture = 0;
  double side_texels_per_m = 2000.0;
  std::string what;   // "bench", "panel", "chip", "letter A", ...
};

struct LetterTarget {
  char letter = 'A';
  geo::Vec3 centre;   // on the card's top face
  double size = 0.05; // card edge, m
};

struct SyntheticScene {
  std::vector<cv::Mat> textures;   // CV_8UC3 RGB
  std::vector<SceneBox> boxes;
  std::vector<LetterTarget> targets;
  // Points on visible surfaces (top faces), for tests and plane fits with known truth.
  std::vector<geo::Vec3> sample_surface_points(int count, uint64_t seed) const;
  // How far `p` is from the scene's surface (the boundary of the union of the boxes), m:
  // the truth a reconstructed point is scored against.
  double distance_to_surface(const geo::Vec3& p) const;

  // The true surface as triangles (each box's top and sides, outward), faces cut into
  // squares of at most `max_edge` metres: the mesh a perfect reconstruction would carve.
  struct TriangleMesh {
    std::vector<Eigen::Vector3f> vertices;
    std::vector<std::array<uint32_t, 3>> triangles;
  };
  TriangleMesh surface_mesh(double max_edge) const;

  // The standard bench; the same for every run (the run's seed changes noise, not the scene).
  static SyntheticScene workbench();
};

}  // namespace pd::mocks
