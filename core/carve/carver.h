#pragma once
// Incremental free-space carving (the paper's section III): space is split by the 3D
// Delaunay triangulation of the map points; every observation (a keyframe's camera centre
// O seeing point P) says the segment OP is empty, so every tetrahedron it crosses is carved;
// the facets between carved and uncarved tetrahedra are the scene surface.
//
// Incremental: each cell keeps the ids of the rays that cross its interior. Inserting a
// point replaces only its conflict cells and puts only the rays that crossed them into the
// new cells (the paper's Fig. 5); removing or moving a point does the same in the hole it
// leaves. One exact test decides whether a ray crosses a cell, so the incremental result
// equals the batch one (on exactly degenerate input, see docs/carving.md). The mesh is kept as a set of boundary
// facets updated around the cells that changed, with a version counter and a log, so a
// renderer or the link can take just what changed.
//
// CGAL stays inside carver.cpp (build times); this header is plain Eigen and std.
#include <array>
#include <cstdint>
#include <expected>
#include <memory>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace pd::carve {

// The working volume: points and camera centres must lie inside it. Its corners, pushed out
// by `margin`, are vertices too, so that the triangulation is never empty or flat.
struct WorkingVolume {
  Eigen::Vector3d min{-1, -1, -1}, max{1, 1, 1};
  double margin = 0.5;
};

// Point ids from the reconstruction; ids at or above this are the box corners'.
constexpr uint32_t kFirstBoxId = 0xFFFFFFF0u;

using Triangle = std::array<uint32_t, 3>;   // point ids, ordered so the normal faces free space
using CellKey = std::array<uint32_t, 4>;    // point ids, sorted

struct Mesh {
  std::vector<uint32_t> point_ids;          // vertex i is point point_ids[i]
  std::vector<Eigen::Vector3d> vertices;
  std::vector<Eigen::Vector3d> normals;     // area-weighted, facing free space
  std::vector<std::array<uint32_t, 3>> triangles;   // indices into vertices
};

// The facets that changed between two versions, in point ids.
struct MeshDelta {
  uint64_t from = 0, to = 0;
  std::vector<Triangle> added, removed;
};

struct CarveCounters {
  uint64_t points = 0, rays = 0, cells = 0, carved_cells = 0, facets = 0;
  uint64_t refused_points = 0;   // outside the volume, duplicates, unknown ids
  uint64_t refused_rays = 0;     // origin outside the volume, unknown point
  uint64_t ray_walks = 0;        // segments walked from camera to point
  uint64_t cells_walked = 0;     // cells those walks went through
  uint64_t unsure_crossings = 0; // ray-cell tests too close to call in floating point (done exactly)
  uint64_t degenerate_walks = 0; // rays through a point or along an edge, searched cell by cell
  uint64_t refill_searches = 0;  // whole stretches of rays in a hole not walked with certainty, tested cell by cell
  uint64_t hole_stretches = 0;   // stretches of rays re-applied in the holes of insertions and removals
  uint64_t hole_cells_walked = 0;   // new cells those stretches' walks went through
  uint64_t hole_rays_measured = 0;  // rays measured in a hole's cells (a cell did not know how they came in, or held their origin)
};

class Carver {
 public:
  explicit Carver(WorkingVolume volume = {});
  ~Carver();
  Carver(Carver&&) noexcept;
  Carver& operator=(Carver&&) noexcept;

  // Events. Each fails, saying why, without changing anything, for bad input.
  std::expected<void, std::string> add_point(uint32_t id, const Eigen::Vector3d& p);
  // A keyframe's new points at once, in space-filling-curve order, as one version.
  // Returns the refused points, each with why.
  std::vector<std::pair<uint32_t, std::string>> add_points(const std::vector<std::pair<uint32_t, Eigen::Vector3d>>& points);
  // Keyframe camera centre `origin` saw point `id`.
  std::expected<void, std::string> add_ray(uint32_t id, const Eigen::Vector3d& origin);
  // A keyframe's rays at once, as one version (one surface update for all of them).
  // Returns the refused rays' points, each with why.
  std::vector<std::pair<uint32_t, std::string>> add_rays(const Eigen::Vector3d& origin, const std::vector<uint32_t>& ids);
  // Bundle adjustment moved the point: its rays follow it.
  std::expected<void, std::string> move_point(uint32_t id, const Eigen::Vector3d& p);
  // An outlier: the point and its rays go.
  std::expected<void, std::string> remove_point(uint32_t id);

  // The same points and rays carved from scratch (the reference for the incremental one).
  Carver rebuilt() const;

  uint64_t version() const;
  CarveCounters counters() const;
  std::set<CellKey> carved_cells() const;
  Mesh mesh() const;
  // What changed since version `v` (all of it when `v` is older than the log keeps).
  MeshDelta delta_since(uint64_t v) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Writers; fail naming the file.
std::expected<void, std::string> write_ply(const Mesh& mesh, const std::string& path);
std::expected<void, std::string> write_obj(const Mesh& mesh, const std::string& path);

}  // namespace pd::carve
