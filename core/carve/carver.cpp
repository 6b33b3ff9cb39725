#include "core/carve/carver.h"

#include <CGAL/Delaunay_triangulation_3.h>
#include <CGAL/Delaunay_triangulation_cell_base_3.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Exact_rational.h>
#include <CGAL/intersections.h>
#include <CGAL/Triangulation_cell_base_with_info_3.h>
#include <CGAL/Triangulation_vertex_base_with_info_3.h>
#include <CGAL/property_map.h>
#include <CGAL/hilbert_sort.h>
#include <CGAL/spatial_sort.h>
#include <CGAL/Spatial_sort_traits_adapter_3.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <map>
#include <numeric>
#include <optional>
#include <unordered_map>
#include <unordered_set>

#include <fmt/format.h>

namespace pd::carve {
namespace {

using K = CGAL::Exact_predicates_inexact_constructions_kernel;
// A cell's list entry: a ray's id and how the ray came into the cell. A walk's certain step
// knows the face; with it, where a ray comes into a hole is read off the list, not measured.
constexpr uint32_t kEntryBits = 3;
constexpr uint32_t kFromOrigin = 4;     // its origin is inside the cell
constexpr uint32_t kEntryUnknown = 7;   // a test decided the cell, or a walk that could not tell the face
constexpr uint32_t kMaxRays = 1u << (32 - kEntryBits);
constexpr uint32_t entry_word(uint32_t ray, uint32_t entry) { return ray << kEntryBits | entry; }
constexpr uint32_t ray_of(uint32_t word) { return word >> kEntryBits; }
constexpr uint32_t entry_of(uint32_t word) { return word & ((1u << kEntryBits) - 1); }
constexpr bool entry_known(uint32_t word) { return entry_of(word) < 4; }

struct CellInfo {
  std::vector<uint32_t> rays;   // the rays that cross this cell, as entry words in ray order
  uint32_t refill = 0;          // the refill that made it (a walk stays in the hole's new cells), or marks it going
  uint32_t fill = 0;            // its index there
  uint8_t listed = 0;           // bit i: facet i is in the surface map (spares a lookup per facet)
  uint32_t refreshed = 0;       // the last event whose end refreshed its facets
};
using Vb = CGAL::Triangulation_vertex_base_with_info_3<uint32_t, K>;
using Cb = CGAL::Triangulation_cell_base_with_info_3<CellInfo, K, CGAL::Delaunay_triangulation_cell_base_3<K>>;
using Tds = CGAL::Triangulation_data_structure_3<Vb, Cb>;
using DT = CGAL::Delaunay_triangulation_3<K, Tds>;
using Cell = DT::Cell_handle;
using Vertex = DT::Vertex_handle;
using Point = K::Point_3;

Point to_cgal(const Eigen::Vector3d& p) { return {p.x(), p.y(), p.z()}; }
Eigen::Vector3d to_eigen(const Point& p) { return {p.x(), p.y(), p.z()}; }

struct RayRecord {
  uint32_t point = 0;
  Eigen::Vector3d origin;
  Eigen::Vector3d end;   // the point's position (kept when it moves)
  bool alive = true;
};

struct PointRecord {
  Vertex vertex;
  std::vector<uint32_t> rays;
};

using FacetKey = std::array<uint32_t, 3>;   // sorted point ids
struct FacetHash {
  size_t operator()(const FacetKey& k) const {
    uint64_t h = k[0];
    h = h * 0x9E3779B97F4A7C15ull ^ k[1];
    h = h * 0x9E3779B97F4A7C15ull ^ k[2];
    return static_cast<size_t>(h ^ (h >> 29));
  }
};

FacetKey sorted(Triangle t) {
  std::sort(t.begin(), t.end());
  return t;
}

}  // namespace

struct Carver::Impl {
  WorkingVolume volume;
  DT dt;
  std::unordered_map<uint32_t, PointRecord> points;
  std::vector<RayRecord> rays;
  std::unordered_map<FacetKey, Triangle, FacetHash> facets;   // the surface: boundary facets, oriented
  struct LogEntry {
    uint64_t version;
    Triangle triangle;
    bool added;
  };
  std::vector<LogEntry> log;
  uint64_t log_start = 0;   // versions before this are no longer in the log
  uint64_t version = 0;
  uint32_t refills = 0;
  uint32_t refreshes = 0;
  bool reference = false;   // the batch reference: rays walked by CGAL's traverser only, not by our own walks
  std::vector<std::pair<uint32_t, uint32_t>> ray_slot;   // per ray: the grouping that saw it last, and its run there
  std::vector<uint32_t> measured;   // per ray: the last refill it had to be measured for
  uint32_t groupings = 0;
  CarveCounters counters;
  Cell hint;

  explicit Impl(WorkingVolume v) : volume(v) {
    const Eigen::Vector3d lo = v.min.array() - v.margin, hi = v.max.array() + v.margin;
    scale = (hi - lo).norm() + std::max(lo.cwiseAbs().maxCoeff(), hi.cwiseAbs().maxCoeff());
    for (uint32_t i = 0; i < 8; ++i) {
      const Point p(i & 1 ? hi.x() : lo.x(), i & 2 ? hi.y() : lo.y(), i & 4 ? hi.z() : lo.z());
      dt.insert(p)->info() = kFirstBoxId + i;
    }
  }

  bool inside(const Eigen::Vector3d& p) const {
    return p.allFinite() && (p.array() >= volume.min.array()).all() && (p.array() <= volume.max.array()).all();
  }
  bool carved(Cell c) const { return !dt.is_infinite(c) && !c->info().rays.empty(); }

  // A tetrahedron as four planes n.x = w, normals pointing inside, each with a bound on the
  // rounding of n.x - w for any x in the working volume. Its vertices' point ids ride
  // along, so that a test needs nothing more from the cell. Plain arrays: the tests run
  // millions of times and must inline.
  struct Tetra {
    double n[4][3], w[4], eps[4];
    std::array<uint32_t, 4> ids;
    double value(int i, const Eigen::Vector3d& x) const { return n[i][0] * x.x() + n[i][1] * x.y() + n[i][2] * x.z() - w[i]; }
    bool has(uint32_t id) const { return (ids[0] == id) | (ids[1] == id) | (ids[2] == id) | (ids[3] == id); }
  };
  Tetra tetra(Cell c) const {
    std::array<Eigen::Vector3d, 4> p;
    Tetra t;
    for (int i = 0; i < 4; ++i) {
      p[i] = to_eigen(c->vertex(i)->point());
      t.ids[i] = c->vertex(i)->info();
    }
    for (int i = 0; i < 4; ++i) {
      const Eigen::Vector3d& q = p[(i + 1) & 3];
      const Eigen::Vector3d e1 = p[(i + 2) & 3] - q, e2 = p[(i + 3) & 3] - q;
      Eigen::Vector3d n = e1.cross(e2);
      if (n.dot(p[i] - q) < 0) n = -n;
      for (int k = 0; k < 3; ++k) t.n[i][k] = n[k];
      t.w[i] = n.dot(q);
      // About 1e3 times the worst rounding of n.x - w for coordinates within `scale`: the
      // normal's own (relative to its edges) and that of its edges' differences, carried
      // over a lever of `scale`. Edge lengths are bounded by their 1-norms (no square roots).
      const double l1 = e1.lpNorm<1>(), l2 = e2.lpNorm<1>();
      t.eps[i] = 1e-13 * scale * (l1 * l2 + scale * (l1 + l2));
    }
    return t;
  }
  // Metres: more than any coordinate or distance in the working volume with its margin.
  double scale = 1.0;

  // The planes of cells recently walked, until the triangulation changes: a keyframe's rays
  // fan out from one camera, through the same cells near it.
  struct TetraSlot {
    const void* cell = nullptr;
    uint64_t epoch = 0;
    Tetra tetra;
  };
  static constexpr size_t kTetraCacheSize = 4096;   // a power of two
  std::vector<TetraSlot> tetra_cache;   // allocated on first use (0.8 MB; a batch reference never needs it)
  uint64_t tds_epoch = 1;   // changes with every insertion and removal (cells are reused)
  const Tetra& cached_tetra(Cell c) {
    if (tetra_cache.empty()) tetra_cache.resize(kTetraCacheSize);
    const void* key = &*c;
    auto& slot = tetra_cache[(reinterpret_cast<uintptr_t>(key) / sizeof(*c)) & (kTetraCacheSize - 1)];
    if (slot.cell != key || slot.epoch != tds_epoch) slot = {key, tds_epoch, tetra(c)};
    return slot.tetra;
  }

  // The cells whose interior a ray crosses. CGAL's traverser finds them quickly, but
  // where the segment runs exactly through a point or along an edge it skips some (and
  // yields some it only touches); a walk that then yields a cell the segment does not cross,
  // or needed exact arithmetic, is redone by a search over every cell the closed segment
  // meets, which is facet-connected and so misses none.
  struct Crossed {
    Cell cell;
    uint32_t entry;   // the face it came in by, kFromOrigin or kEntryUnknown
  };
  std::vector<Crossed> crossed_cells(const RayRecord& ray) {
    ++counters.ray_walks;
    if (!origin_hint_ok()) origin_hint = hint;
    std::vector<Crossed> out;
    if (!reference && walk_from_origin(ray, out)) return out;
    out.clear();
    const uint64_t unsure = counters.unsure_crossings;
    const Vertex end = points.at(ray.point).vertex;
    bool first = true, doubt = false;
    for (Cell c : dt.segment_traverser_cell_handles(to_cgal(ray.origin), to_cgal(ray.end), origin_hint)) {
      if (first) {
        origin_hint = c;   // rays of one keyframe share their origin
        first = false;
      }
      ++counters.cells_walked;
      if (dt.is_infinite(c)) continue;
      if (crosses(c, ray)) {
        out.push_back({c, kEntryUnknown});
      } else if (!c->has_vertex(end)) {
        doubt = true;   // touched only, away from the end: the segment is degenerate here
      }
    }
    if (!doubt && counters.unsure_crossings == unsure) return out;
    ++counters.degenerate_walks;
    out.clear();
    const K::Segment_3 segment(to_cgal(ray.origin), to_cgal(ray.end));
    std::vector<Cell> queue{dt.locate(segment.source(), origin_hint)};
    std::unordered_set<Cell, CGAL::Handle_hash_function> seen{queue.front()};
    while (!queue.empty()) {
      const Cell c = queue.back();
      queue.pop_back();
      if (dt.is_infinite(c)) continue;   // outside the box: the segment never goes there
      if (crosses(c, ray)) out.push_back({c, kEntryUnknown});
      for (int i = 0; i < 4; ++i) {
        const Cell n = c->neighbor(i);
        if (dt.is_infinite(n) || !seen.insert(n).second) continue;
        if (CGAL::do_intersect(segment, dt.tetrahedron(n))) queue.push_back(n);
      }
    }
    return out;
  }

  // The cells a ray crosses by its own walk: from the cell holding its origin, out through
  // the face it leaves by, to the cell with its end as a vertex. False where the walk cannot
  // be trusted (the origin on a face, the ray through an edge or a point, or along a face):
  // then CGAL's traverser, the exact test and the search below decide.
  bool walk_from_origin(const RayRecord& ray, std::vector<Crossed>& out) {
    DT::Locate_type lt;
    int li, lj;
    Cell c = dt.locate(to_cgal(ray.origin), lt, li, lj, origin_hint);
    if (lt != DT::CELL || dt.is_infinite(c)) return false;
    origin_hint = c;   // rays of one keyframe share their origin
    uint32_t entry = kFromOrigin;
    for (size_t steps = 0; steps <= dt.number_of_cells(); ++steps) {
      const Tetra& t = cached_tetra(c);
      ++counters.cells_walked;
      // Crossed without a test: the origin is strictly inside the first cell, and each step
      // is certain to go on through the inside of a face.
      out.push_back({c, entry});
      // A cell with the ray's end as a vertex holds the rest of it (it is convex).
      if (t.has(ray.point)) return true;
      const Ends v(t, ray.origin, ray.end);
      const Step x = step(t, v, true);
      if (x.face < 0 || !x.sure || x.s > 1 + x.err) return false;
      const Cell next = c->neighbor(x.face);
      if (dt.is_infinite(next)) return false;
      entry = static_cast<uint32_t>(next->index(c));
      c = next;
    }
    return false;
  }

  // Where ray r is in a cell's list (in ray order), or where it would go.
  static std::vector<uint32_t>::iterator find_ray(CellInfo& info, uint32_t r) {
    return std::lower_bound(info.rays.begin(), info.rays.end(), entry_word(r, 0));
  }
  // Records a ray in the cells it crosses; `changed` collects the cells that became
  // carved. Ray lists stay sorted: a new ray is the newest id (appended); a ray put back
  // (its point moved) is inserted in order.
  enum class Walk { First, Again };
  void walk(uint32_t r, std::vector<Cell>& changed, Walk mode) {
    for (const auto& [c, entry] : crossed_cells(rays[r])) {
      auto& list = c->info().rays;
      const uint32_t word = entry_word(r, entry);
      if (mode == Walk::First) {
        if (list.empty()) changed.push_back(c);
        list.push_back(word);
        continue;
      }
      auto at = find_ray(c->info(), r);
      if (at != list.end() && ray_of(*at) == r) continue;
      if (list.empty()) changed.push_back(c);
      list.insert(at, word);
    }
  }
  Cell origin_hint;
  bool origin_hint_ok() const { return origin_hint != Cell() && alive(origin_hint); }
  // Whether a handle kept from before an insertion or removal is still a cell (its slot may
  // hold a newer one, which serves as well). The container keeps its blocks until it is
  // cleared, so the slot can be read; TDS::is_cell would search every block for it.
  bool alive(Cell c) const { return dt.tds().cells().is_used(c); }

  // Takes a ray out of every cell it crosses; `changed` collects those no longer carved.
  void unwalk(uint32_t r, std::vector<Cell>& changed) {
    for (const auto& x : crossed_cells(rays[r])) {
      const Cell c = x.cell;
      auto& list = c->info().rays;
      auto it = find_ray(c->info(), r);
      if (it == list.end() || ray_of(*it) != r) continue;
      list.erase(it);
      if (list.empty()) changed.push_back(c);
    }
  }

  // The surface facet between c and its neighbour i, if it is one: finite on both sides,
  // carved on exactly one, no box corner in it; oriented to face the carved side.
  std::optional<Triangle> surface_facet(Cell c, int i) const {
    const Cell n = c->neighbor(i);
    if (dt.is_infinite(c) || dt.is_infinite(n) || carved(c) == carved(n)) return std::nullopt;
    Triangle t;
    std::array<Point, 3> p;
    for (int k = 0; k < 3; ++k) {
      const Vertex v = c->vertex((i + 1 + k) & 3);
      if (v->info() >= kFirstBoxId) return std::nullopt;
      t[k] = v->info();
      p[k] = v->point();
    }
    // The free side is the carved cell's: its vertex opposite the facet.
    const Point free = carved(c) ? c->vertex(i)->point() : n->vertex(n->index(c))->point();
    if (CGAL::orientation(p[0], p[1], p[2], free) == CGAL::NEGATIVE) std::swap(t[1], t[2]);
    return t;
  }
  FacetKey facet_key(Cell c, int i) const {
    FacetKey key;
    for (int k = 0; k < 3; ++k) key[k] = c->vertex((i + 1 + k) & 3)->info();
    return sorted(key);
  }
  // Both cells of a facet say whether it is listed.
  void set_listed(Cell c, int i, bool on) {
    const Cell n = c->neighbor(i);
    const int j = n->index(c);
    const auto bit = [](int k) { return static_cast<uint8_t>(1u << k); };
    if (on) {
      c->info().listed |= bit(i);
      n->info().listed |= bit(j);
    } else {
      c->info().listed &= static_cast<uint8_t>(~bit(i));
      n->info().listed &= static_cast<uint8_t>(~bit(j));
    }
  }
  bool listed(Cell c, int i) const { return c->info().listed & (1u << i); }

  void forget_facets(Cell c) {
    for (int i = 0; i < 4; ++i) {
      if (!listed(c, i)) continue;
      auto it = facets.find(facet_key(c, i));
      set_listed(c, i, false);
      if (it == facets.end()) continue;
      log.push_back({version + 1, it->second, false});
      facets.erase(it);
    }
  }
  void refresh_facets(Cell c) {
    for (int i = 0; i < 4; ++i) {
      const auto t = surface_facet(c, i);
      if (!t && !listed(c, i)) continue;
      const FacetKey k = facet_key(c, i);
      auto it = facets.find(k);
      if (t && it == facets.end()) {
        facets.emplace(k, *t);
        log.push_back({version + 1, *t, true});
        set_listed(c, i, true);
      } else if (!t && it != facets.end()) {
        log.push_back({version + 1, it->second, false});
        facets.erase(it);
        set_listed(c, i, false);
      } else if (t && it->second != *t) {   // turned over: the free side changed
        log.push_back({version + 1, it->second, false});
        log.push_back({version + 1, *t, true});
        it->second = *t;
      }
    }
  }
  void finish_event(std::vector<Cell>& touched) {
    const uint32_t stamp = ++refreshes;   // a cell touched many times is refreshed once
    for (Cell c : touched)
      if (alive(c) && c->info().refreshed != stamp) {
        c->info().refreshed = stamp;
        refresh_facets(c);
      }
    ++version;
    // Keep the log bounded: a consumer further behind gets everything instead.
    if (log.size() > 4 * facets.size() + 100000) {
      log.clear();
      log_start = version;
    }
  }


  // Whether segment a-b meets the open tetrahedron, decided in floating point only where
  // the rounding bounds leave no doubt.
  enum class Crossing { No, Yes, Unsure };
  // The four planes' values at a segment's ends: what a test and a walk's step share.
  struct Ends {
    double a[4], b[4];
    Ends(const Tetra& t, const Eigen::Vector3d& from, const Eigen::Vector3d& to) {
      for (int i = 0; i < 4; ++i) a[i] = t.value(i, from), b[i] = t.value(i, to);
    }
  };
  static Crossing crossing(const Tetra& t, const Ends& v) {
    const double *fa = v.a, *fb = v.b;
    for (int i = 0; i < 4; ++i)
      if (fa[i] < -t.eps[i] && fb[i] < -t.eps[i]) return Crossing::No;   // both outside one face
    double t0 = 0.0, t1 = 1.0, e0 = 0.0, e1 = 0.0;
    bool unsure = false;
    for (int i = 0; i < 4; ++i) {
      const double f0 = fa[i], f1 = fb[i], eps = t.eps[i];
      if (f0 > eps && f1 > eps) continue;
      const double df = f1 - f0;
      if (std::abs(df) <= 2 * eps) {   // along the face's plane
        unsure = true;
        continue;
      }
      const double x = f0 / -df, ex = 2 * eps / std::abs(df);
      if (df > 0) {
        if (x > t0) t0 = x;
        e0 = std::max(e0, ex);
      } else {
        if (x < t1) t1 = x;
        e1 = std::max(e1, ex);
      }
    }
    const double gap = t1 - t0, margin = e0 + e1 + 1e-12;
    if (gap < -margin) return Crossing::No;
    return unsure || gap <= margin ? Crossing::Unsure : Crossing::Yes;
  }
  // The same for a cell with the segment's end b as its vertex j, exactly: the segment
  // meets its interior iff it does so next to b, iff a lies strictly inside the cell's cone
  // at b (on the inner side of the three faces through b).
  bool crosses_at_end(Cell c, int j, const Point& a) const {
    std::array<Point, 4> p;
    for (int k = 0; k < 4; ++k) p[k] = c->vertex(k)->point();
    for (int i = 0; i < 4; ++i) {
      if (i == j) continue;
      std::array<Point, 4> q = p;
      q[i] = a;
      if (CGAL::orientation(q[0], q[1], q[2], q[3]) != CGAL::POSITIVE) return false;
    }
    return true;
  }
  // The same in exact rationals for any cell. With vertex i replaced by x, the cell's
  // orientation (positive inside) is linear along the segment; the segment is inside where
  // all four are positive: an open interval, whose ends are compared exactly.
  static bool crosses_exactly(Cell c, const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
    using Q = CGAL::Exact_rational;
    auto face_value = [&](int i, const Eigen::Vector3d& x) -> Q {   // Q, not an expression of locals
      std::array<std::array<Q, 3>, 4> p;
      for (int k = 0; k < 4; ++k) {
        const Eigen::Vector3d v = k == i ? x : to_eigen(c->vertex(k)->point());
        p[k] = {Q(v.x()), Q(v.y()), Q(v.z())};
      }
      std::array<std::array<Q, 3>, 3> m;
      for (int r = 0; r < 3; ++r)
        for (int k = 0; k < 3; ++k) m[r][k] = p[r + 1][k] - p[0][k];
      return m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1]) - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0]) +
             m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0]);
    };
    std::optional<Q> lo, hi;   // inside for lo < t < hi
    for (int i = 0; i < 4; ++i) {
      const Q fa = face_value(i, a), fb = face_value(i, b);
      if (fa > 0 && fb > 0) continue;
      if (fa <= 0 && fb <= 0) return false;
      const Q r = fa / (fa - fb);
      if (fa > 0) {
        if (!hi || r < *hi) hi = r;
      } else if (!lo || r > *lo) {
        lo = r;
      }
    }
    return !lo || !hi || *lo < *hi;
  }
  // Whether a ray crosses a finite cell's interior, exactly, even where the geometry is
  // degenerate (a ray through a point or along a facet): it decides every cell that a walk
  // does not reach by certain steps, and every cell of the batch reference.
  bool crosses(Cell c, const RayRecord& ray) { return crosses(c, ray, tetra(c)); }
  bool crosses(Cell c, const RayRecord& ray, const Tetra& t) { return crosses(c, ray, t, Ends(t, ray.origin, ray.end)); }
  bool crosses(Cell c, const RayRecord& ray, const Tetra& t, const Ends& v) {
    for (int j = 0; j < 4; ++j)
      if (t.ids[j] == ray.point) return crosses_at_end(c, j, to_cgal(ray.origin));
    const Crossing x = crossing(t, v);
    if (x != Crossing::Unsure) return x == Crossing::Yes;
    ++counters.unsure_crossings;
    return crosses_exactly(c, ray.origin, ray.end);
  }
  // A ray that crossed a cell about to go, with the part of its segment inside that cell.
  struct Affected {
    uint32_t ray;
    double t0, t1;
    bool whole = false;   // the part came out empty in floating point: search all of the ray
    // Not measured: the cell's list said which face the ray came in by, and that face is on
    // the hole's boundary. A stretch starts here; it is walked alone, to where it leaves.
    bool known = false;
    // Where it came into this cell, if certainly through the inside of a face on the
    // boundary of the hole: the cell outside that face and the face's index there. After
    // the event that cell's neighbour there is the new cell the ray enters the hole by.
    Cell outside{};
    int outside_facet = -1;
  };
  // The rays' stretches through the cells about to go. A ray whose every entry in them is
  // known needs no geometry: only its parts that came in from outside the hole are kept, as
  // the starts of its walks. Any other ray is measured in each of these cells.
  void collect_rays(const std::vector<Cell>& cells, std::vector<Affected>& out) {
    const uint32_t going = ++refills;   // marks the cells that go (their stamp is free now)
    for (Cell c : cells) c->info().refill = going;
    if (measured.size() < rays.size()) measured.resize(rays.size(), 0);
    for (Cell c : cells)
      if (!dt.is_infinite(c))
        for (uint32_t w : c->info().rays)
          if (!entry_known(w) && measured[ray_of(w)] != going) {
            measured[ray_of(w)] = going;
            ++counters.hole_rays_measured;
          }
    for (Cell c : cells) {
      if (dt.is_infinite(c) || c->info().rays.empty()) continue;
      std::optional<Tetra> t;   // for the measured rays only
      for (uint32_t w : c->info().rays) {
        const uint32_t r = ray_of(w);
        if (measured[r] != going) {
          const Cell n = entry_known(w) ? c->neighbor(static_cast<int>(entry_of(w))) : dt.infinite_cell();
          if (dt.is_infinite(n)) {
            // Cannot be (the hull is the box; the first pass marked every ray with a face not
            // known), but if it were: search all of the ray.
            out.push_back({r, 0.0, 1.0, true});
          } else if (n->info().refill != going) {
            Affected a{r, 0.0, 0.0, false, true};
            a.outside = n, a.outside_facet = n->index(c);
            out.push_back(a);
          }
          continue;
        }
        if (!t) t = tetra(c);
        const RayRecord& ray = rays[r];
        const Ends v(*t, ray.origin, ray.end);
        const Step in = step(*t, v, false);
        // Where it leaves the cell, estimated (no face needed): too early splits a stretch,
        // too late is caught by the search past the walk's exit; neither loses a cell.
        double leaves = 1.0;
        for (int j = 0; j < 4; ++j)
          if (v.b[j] < v.a[j]) leaves = std::min(leaves, v.a[j] / (v.a[j] - v.b[j]));
        const double t0 = std::max(0.0, in.s), t1 = leaves;
        if (in.face < 0 || t0 > t1 + 1e-9) {
          out.push_back({r, 0.0, 1.0, true});   // numerically missed: all of it
          continue;
        }
        Affected a{r, t0, t1};
        if (in.sure && in.s > in.err) {
          const Cell n = c->neighbor(in.face);
          if (!dt.is_infinite(n) && n->info().refill != going) a.outside = n, a.outside_facet = n->index(c);
        }
        out.push_back(a);
      }
    }
  }

  // Where segment a + s (b - a) leaves a tetrahedron it is inside of (forward) or entered it
  // (backward): the parameter, the face, and whether that is certain in floating point (no
  // other face within the rounding bounds, the segment not along the face).
  struct Step {
    double s;
    int face;
    bool sure;
    double err = 0.0;   // bound on the rounding of s
  };
  [[gnu::always_inline]] static Step step(const Tetra& t, const Ends& v, bool forward) {
    const double far = forward ? std::numeric_limits<double>::infinity() : -std::numeric_limits<double>::infinity();
    double x[4], err[4];
    bool sure = true;
    int best = -1;
    for (int i = 0; i < 4; ++i) {
      const double f0 = v.a[i], f1 = v.b[i], df = f1 - f0, eps = t.eps[i];
      x[i] = far;   // not a face it may leave by
      err[i] = 0.0;
      if (std::abs(df) <= 2 * eps) {
        if (std::min(f0, f1) <= eps) sure = false;   // along a face it may leave by
        continue;
      }
      if (forward ? df > 0 : df < 0) continue;   // a face it moves away from
      const double inv = 1.0 / df;   // one division (rounding of x: ulps, far below the 1e-12)
      x[i] = -f0 * inv, err[i] = 2 * eps * std::abs(inv) + 1e-12;
      if (best < 0 || (forward ? x[i] < x[best] : x[i] > x[best])) best = i;
    }
    if (best < 0) return {far, -1, false};
    // Certain only if no other face's range, by its own bound, reaches the best one's.
    for (int i = 0; i < 4; ++i)
      if (i != best && (forward ? x[i] - err[i] <= x[best] + err[best] : x[i] + err[i] >= x[best] - err[best]))
        sure = false;
    return {x[best], best, sure, err[best]};
  }

  // Puts each live ray of `affected` (those that crossed the cells that went) into the new
  // `cells` that fill their hole and that it crosses. Each stretch of a ray inside the hole
  // is walked, facet by facet until it leaves the hole: forward from the new cell it enters
  // the hole by, where that is known, else both ways from the new cell holding a point of
  // it. Where the walk is not certain (the ray through an edge or a point of the hole, or
  // along a face) the stretch is tested against every new cell near it instead, each by the
  // exact test.
  struct Fill {
    Cell cell;
    Tetra tetra;
    Eigen::AlignedBox3d box;
  };
  // Reused by every insertion and removal (they never nest): spares their allocations.
  struct Scratch {
    std::vector<Cell> going, fresh;
    std::vector<DT::Facet> boundary;
    std::vector<Affected> affected, sorted;
    std::vector<uint32_t> distinct, seen;
    std::vector<uint8_t> crossed;
    std::vector<Fill> fill;
  } scratch;
  void refill(const std::vector<Cell>& cells, std::vector<Affected>& affected, std::vector<Cell>& touched) {
    // By ray, then by where each part starts. The distinct rays are found through a
    // per-ray slot, so only they are sorted (about a third of the parts), then each
    // measured ray's few parts. (Listing the rays as met instead, with lists out of order,
    // spared the sort but made moves half as slow again: docs/carving.md.)
    {
      if (ray_slot.size() < rays.size()) ray_slot.resize(rays.size(), {0, 0});
      const uint32_t group_id = ++groupings;
      auto& distinct = scratch.distinct;
      distinct.clear();
      for (const Affected& x : affected) {
        auto& [id, count] = ray_slot[x.ray];
        if (id != group_id) {
          id = group_id, count = 0;
          distinct.push_back(x.ray);
        }
        ++count;
      }
      std::sort(distinct.begin(), distinct.end());
      uint32_t at = 0;
      for (uint32_t r : distinct) {
        at += ray_slot[r].second;
        ray_slot[r].second = at;   // now: the end of its run
      }
      auto& sorted_parts = scratch.sorted;
      sorted_parts.resize(affected.size());
      for (auto it = affected.rbegin(); it != affected.rend(); ++it) sorted_parts[--ray_slot[it->ray].second] = *it;
      for (size_t i = 0; i < sorted_parts.size();) {
        size_t j = i + 1;
        while (j < sorted_parts.size() && sorted_parts[j].ray == sorted_parts[i].ray) ++j;
        if (j - i > 1 && !sorted_parts[i].known)   // known starts are walked one by one
          std::sort(sorted_parts.begin() + static_cast<long>(i), sorted_parts.begin() + static_cast<long>(j),
                    [](const Affected& x, const Affected& y) { return x.t0 < y.t0; });
        i = j;
      }
      std::swap(affected, sorted_parts);
    }
    auto& fill = scratch.fill;
    fill.clear();
    const uint32_t refill_id = ++refills;
    Eigen::AlignedBox3d all;
    for (Cell c : cells) {
      if (dt.is_infinite(c)) continue;
      Fill f{c, tetra(c), {}};
      for (int k = 0; k < 4; ++k) f.box.extend(to_eigen(c->vertex(k)->point()));
      all.extend(f.box);
      c->info().refill = refill_id;
      c->info().fill = static_cast<uint32_t>(fill.size());
      fill.push_back(f);
    }
    if (fill.empty()) return;
    // A big hole (a point far from the others: hundreds of cells, thousands of rays) is
    // binned in a grid, so that finding a walk's first cell and a search look only near it.
    const int g = fill.size() > 64 ? std::clamp(static_cast<int>(std::cbrt(static_cast<double>(fill.size()) / 4.0)), 1, 16) : 1;
    const Eigen::Array3d bin_size = (all.sizes().array() / g).max(1e-12);
    auto bin = [&](const Eigen::Vector3d& p) {
      return ((p - all.min()).array() / bin_size).floor().max(0.0).min(g - 1.0).cast<int>().eval();
    };
    std::vector<std::vector<uint32_t>> bins(g > 1 ? static_cast<size_t>(g * g * g) : 0);
    auto for_near = [&](const Eigen::AlignedBox3d& box, auto&& f) {   // f(k) true: stop
      if (g == 1) {
        for (uint32_t k = 0; k < fill.size(); ++k)
          if (fill[k].box.intersects(box) && f(k)) return;
        return;
      }
      const Eigen::Array3i lo = bin(box.min()), hi = bin(box.max());
      for (int x = lo.x(); x <= hi.x(); ++x)
        for (int y = lo.y(); y <= hi.y(); ++y)
          for (int z = lo.z(); z <= hi.z(); ++z)
            for (uint32_t k : bins[static_cast<size_t>((x * g + y) * g + z)])
              if (fill[k].box.intersects(box) && f(k)) return;
    };
    for (uint32_t k = 0; g > 1 && k < fill.size(); ++k) {
      const Eigen::Array3i lo = bin(fill[k].box.min()), hi = bin(fill[k].box.max());
      for (int x = lo.x(); x <= hi.x(); ++x)
        for (int y = lo.y(); y <= hi.y(); ++y)
          for (int z = lo.z(); z <= hi.z(); ++z) bins[static_cast<size_t>((x * g + y) * g + z)].push_back(k);
    }
    auto& seen = scratch.seen;
    auto& crossed = scratch.crossed;
    seen.assign(fill.size(), 0);
    crossed.assign(fill.size(), 0);
    uint32_t stamp = 0;
    uint32_t r = 0;
    const RayRecord* ray = nullptr;
    // Decides one new cell for the ray, once: a walk's cell is crossed without a test (the
    // walk began strictly inside a cell and went on only through the inside of a face, by
    // certain steps), a search's by the exact test. False where a walk reaches a cell a
    // search found not crossed (the walk cannot be trusted), and for a search's miss (which
    // its caller ignores). A walk says which face the ray came in by, where it knows.
    auto decide = [&](uint32_t k, bool walked, const Ends& v, uint32_t entry) {
      if (seen[k] == stamp) return !walked || crossed[k];
      seen[k] = stamp;
      Fill& f = fill[k];
      crossed[k] = walked || crosses(f.cell, *ray, f.tetra, v);
      if (!crossed[k]) return false;
      auto& info = f.cell->info();
      if (info.rays.empty()) {
        touched.push_back(f.cell);
        info.rays.reserve(8);   // new cells take about ten rays at 5k points: spares most regrowth
      }
      info.rays.push_back(entry_word(r, walked ? entry : kEntryUnknown));   // rays come in order: lists stay sorted
      return true;
    };
    auto in_hole = [&](Cell c) { return !dt.is_infinite(c) && c->info().refill == refill_id; };
    // The stretch [t0, t1] tested against every new cell whose box meets it, widened by
    // `pad` (of the ray's length) and `pad_m` (metres): well past the rounding of its ends.
    auto test_stretch = [&](double t0, double t1, double pad, double pad_m) {
      const Eigen::Vector3d d = ray->end - ray->origin;
      Eigen::AlignedBox3d part(ray->origin + std::max(0.0, t0 - pad) * d);
      part.extend(ray->origin + std::min(1.0, t1 + pad) * d);
      part.min().array() -= pad_m;
      part.max().array() += pad_m;
      if (!all.intersects(part)) return;
      for_near(part, [&](uint32_t k) {
        if (seen[k] != stamp) decide(k, false, Ends(fill[k].tetra, ray->origin, ray->end), kEntryUnknown);
        return false;
      });
    };
    // The walk of one stretch, from its entry or both ways from the point at s; false where
    // it cannot be trusted. Where it leaves the hole short of the stretch's ends (rounding,
    // or the ray out and back in past a reflex edge) the rest of the stretch is searched.
    auto walk_stretch = [&](const Affected& first, double s, double t0, double t1) {
      ++counters.hole_stretches;
      // From where it came into the hole, if that is known for sure: forward only. Else from
      // the new cell that holds q well inside (q is inside the hole: one of them does).
      std::optional<uint32_t> start;
      bool both_ways = true;
      uint32_t start_entry = kEntryUnknown;
      if (first.outside_facet >= 0) {
        const Cell entered = first.outside->neighbor(first.outside_facet);
        if (in_hole(entered)) {
          start = entered->info().fill, both_ways = false;
          start_entry = static_cast<uint32_t>(entered->index(first.outside));
        }
      }
      if (!start && first.known) return false;
      if (!start) {
        const Eigen::Vector3d q = ray->origin + s * (ray->end - ray->origin);
        for_near(Eigen::AlignedBox3d(q, q), [&](uint32_t k) {
          const Tetra& t = fill[k].tetra;
          bool near_face = false;
          for (int i = 0; i < 4; ++i) {
            const double v = t.value(i, q);
            if (v < -t.eps[i]) return false;        // outside by this face: not this cell
            near_face |= v <= t.eps[i];             // on a face, or too close to call
          }
          if (!near_face) start = k;
          return true;   // this cell, or too close to tell which: done either way
        });
      }
      if (!start) return false;
      struct Rest {
        double t0, t1, pad;
      } rest[2];
      int rests = 0;
      for (bool forward : {true, false}) {
        if (!forward && !both_ways) break;
        uint32_t k = *start;
        uint32_t entry = forward ? start_entry : kEntryUnknown;   // the face this cell is entered by
        for (size_t steps = 0;; ++steps) {
          if (steps > fill.size()) return false;
          const Tetra& t = fill[k].tetra;
          const Ends v(t, ray->origin, ray->end);
          // A cell with the ray's end as a vertex holds the rest of it (it is convex).
          if (forward && t.has(ray->point)) {
            if (!decide(k, true, v, entry)) return false;
            break;
          }
          const Step x = step(t, v, forward);
          if (x.face < 0 || !x.sure) return false;
          if (forward && x.s > 1 + x.err) return false;   // the end inside a cell: rounding went wrong
          if (!forward && std::abs(x.s) <= x.err) return false;   // the origin on a face: too close to call
          // Going back, a step finds the face this cell was entered by (or the origin inside).
          if (!forward) entry = x.s < 0 ? kFromOrigin : static_cast<uint32_t>(x.face);
          if (!decide(k, true, v, entry)) return false;
          if (!forward && steps == 0) {   // the start, listed going forward, before this was known
            auto& list = fill[k].cell->info().rays;
            if (!list.empty() && ray_of(list.back()) == r) list.back() = entry_word(r, entry);
          }
          ++counters.hole_cells_walked;
          if (!forward && x.s < 0) break;   // entered before the origin: the origin is inside
          const Cell next = fill[k].cell->neighbor(x.face);
          if (!in_hole(next)) {
            // Short of the stretch's end (its parts' rounding, or the ray out and back in past
            // a reflex edge of the hole): the rest is searched.
            if (forward && x.s < t1) rest[rests++] = {x.s, t1, x.err + 1e-9};
            if (!forward && x.s > t0) rest[rests++] = {t0, x.s, x.err + 1e-9};
            break;
          }
          if (forward) entry = static_cast<uint32_t>(next->index(fill[k].cell));
          k = next->info().fill;
        }
      }
      for (int j = 0; j < rests; ++j) test_stretch(rest[j].t0, rest[j].t1, rest[j].pad, 1e-9);
      return true;
    };
    for (size_t i = 0; i < affected.size();) {
      r = affected[i].ray;
      ray = &rays[r];
      ++stamp;
      while (i < affected.size() && affected[i].ray == r) {
        // One stretch: the parts in the cells that went that meet end to end. The walk
        // starts where the first came into the hole, or from the middle of the longest part.
        const Affected& first = affected[i];
        if (first.known) {   // a start read off a list: walked alone, to where it leaves the hole
          ++i;
          if (ray->alive && !walk_stretch(first, 0.0, 0.0, -1.0)) {
            ++counters.refill_searches;
            test_stretch(0.0, 1.0, 1e-4, 1e-6);
          }
          continue;
        }
        double t0 = affected[i].t0, t1 = affected[i].t1, mid = 0.5 * (t0 + t1), longest = t1 - t0;
        bool whole = affected[i].whole;
        for (++i; i < affected.size() && affected[i].ray == r && affected[i].t0 <= t1 + 1e-9; ++i) {
          t1 = std::max(t1, affected[i].t1);
          whole |= affected[i].whole;
          if (affected[i].t1 - affected[i].t0 > longest)
            longest = affected[i].t1 - affected[i].t0, mid = 0.5 * (affected[i].t0 + affected[i].t1);
        }
        if (!ray->alive) continue;
        if (whole || longest < 1e-9 || !walk_stretch(first, mid, t0, t1)) {
          ++counters.refill_searches;
          test_stretch(t0, t1, 1e-4, 1e-6);
        }
      }
    }
  }

  // Inserts a vertex in the hole of its conflict cells and puts the rays that crossed
  // them into the new cells.
  Vertex insert(uint32_t id, const Point& p, Cell where, std::vector<Cell>& touched) {
    auto& conflicts = scratch.going;
    auto& boundary = scratch.boundary;
    auto& affected = scratch.affected;
    conflicts.clear(), boundary.clear(), affected.clear();
    dt.find_conflicts(p, where, std::back_inserter(boundary), std::back_inserter(conflicts));
    collect_rays(conflicts, affected);
    for (Cell c : conflicts) forget_facets(c);
    ++tds_epoch;
    const Vertex v = dt.insert_in_hole(p, conflicts.begin(), conflicts.end(), boundary.front().first, boundary.front().second);
    v->info() = id;
    auto& star = scratch.fresh;
    star.clear();
    dt.incident_cells(v, std::back_inserter(star));
    touched.insert(touched.end(), star.begin(), star.end());
    points[id].vertex = v;
    hint = star.front();   // the located cell is gone with the conflict zone
    refill(star, affected, touched);
    return v;
  }

  // Locates a new point; refuses one on an existing vertex.
  std::expected<Cell, std::string> locate_new(const Point& p) const {
    DT::Locate_type lt;
    int li, lj;
    const Cell c = dt.locate(p, lt, li, lj, hint);
    if (lt == DT::VERTEX) return std::unexpected(fmt::format("coincides with point {}", c->vertex(li)->info()));
    return c;
  }

  // Removes a vertex and puts the rays that crossed the cells around it into the new ones.
  void remove(Vertex v, std::vector<Cell>& touched) {
    auto& star = scratch.going;
    auto& affected = scratch.affected;
    auto& fresh = scratch.fresh;
    star.clear(), affected.clear(), fresh.clear();
    dt.incident_cells(v, std::back_inserter(star));
    collect_rays(star, affected);
    for (Cell c : star) forget_facets(c);
    ++tds_epoch;
    dt.remove_and_give_new_cells(v, std::back_inserter(fresh));
    // The neighbours of the new cells may change side of a facet too.
    touched.insert(touched.end(), fresh.begin(), fresh.end());
    hint = fresh.empty() ? Cell() : fresh.front();
    refill(fresh, affected, touched);
  }
};

Carver::Carver(WorkingVolume volume) : impl_(std::make_unique<Impl>(volume)) {}
Carver::~Carver() = default;
Carver::Carver(Carver&&) noexcept = default;
Carver& Carver::operator=(Carver&&) noexcept = default;

std::expected<void, std::string> Carver::add_point(uint32_t id, const Eigen::Vector3d& p) {
  const auto refused = add_points({{id, p}});
  if (!refused.empty()) return std::unexpected(refused.front().second);
  return {};
}

std::vector<std::pair<uint32_t, std::string>> Carver::add_points(
    const std::vector<std::pair<uint32_t, Eigen::Vector3d>>& batch) {
  auto& m = *impl_;
  std::vector<std::pair<uint32_t, std::string>> refused;
  auto refuse = [&](uint32_t id, std::string why) {
    ++m.counters.refused_points;
    refused.emplace_back(id, fmt::format("carve: point {}: {}", id, why));
  };
  // Checked in the caller's order, so that of an id given twice, or of two points at one
  // place, the first is the one that counts, whatever order they then go in.
  std::unordered_set<uint32_t> ids;
  std::map<std::array<double, 3>, uint32_t> first_at;
  std::vector<size_t> order;   // the points that pass
  std::vector<Point> where(batch.size(), Point(0, 0, 0));
  for (size_t i = 0; i < batch.size(); ++i) {
    const auto& [id, p] = batch[i];
    const bool repeated = !ids.insert(id).second;
    if (id >= kFirstBoxId) {
      refuse(id, "id is reserved for the working volume's corners");
    } else if (repeated || m.points.contains(id)) {
      refuse(id, repeated ? "given twice in one batch" : "already in the map (move it instead)");
    } else if (!m.inside(p)) {
      refuse(id, fmt::format("({:.3f}, {:.3f}, {:.3f}) is outside the working volume", p.x(), p.y(), p.z()));
    } else if (const auto [it, first] = first_at.emplace(std::array<double, 3>{p.x(), p.y(), p.z()}, id); !first) {
      refuse(id, fmt::format("coincides with point {}", it->second));
    } else {
      where[i] = to_cgal(p);
      order.push_back(i);
    }
  }
  // In Hilbert order, not CGAL's randomized one: each point is located from the last one's
  // cells, and the holes of one point after another meet the same cells and rays while they
  // are in cache.
  CGAL::hilbert_sort(order.begin(), order.end(),
                     CGAL::Spatial_sort_traits_adapter_3<K, CGAL::Pointer_property_map<Point>::type>(
                         CGAL::make_property_map(where)));
  std::vector<Cell> touched;
  for (size_t i : order) {
    const uint32_t id = batch[i].first;
    const auto c = m.locate_new(where[i]);   // on a point already in the map: refused
    if (!c) {
      refuse(id, c.error());
      continue;
    }
    m.insert(id, where[i], *c, touched);
  }
  if (refused.size() == batch.size()) return refused;   // nothing changed: no new version
  m.finish_event(touched);
  return refused;
}

std::expected<void, std::string> Carver::add_ray(uint32_t id, const Eigen::Vector3d& origin) {
  const auto refused = add_rays(origin, {id});
  if (!refused.empty()) return std::unexpected(refused.front().second);
  return {};
}

std::vector<std::pair<uint32_t, std::string>> Carver::add_rays(const Eigen::Vector3d& origin,
                                                                const std::vector<uint32_t>& ids) {
  auto& m = *impl_;
  std::vector<std::pair<uint32_t, std::string>> refused;
  auto refuse = [&](uint32_t id, std::string why) {
    ++m.counters.refused_rays;
    refused.emplace_back(id, fmt::format("carve: ray to point {}: {}", id, why));
  };
  using Held = decltype(m.points)::value_type;   // a point's id and record
  std::vector<std::pair<Point, Held*>> seen;     // the rays' points
  for (uint32_t id : ids) {
    auto it = m.points.find(id);
    if (it == m.points.end()) {
      refuse(id, "no such point");
    } else if (!m.inside(origin)) {
      refuse(id, "camera outside the working volume");
    } else if (to_eigen(it->second.vertex->point()) == origin) {
      refuse(id, "camera at the point");
    } else if (m.rays.size() + seen.size() >= kMaxRays) {   // ids share a word with the way a ray comes into a cell
      refuse(id, fmt::format("the map holds its most rays ({})", kMaxRays));
    } else {
      seen.emplace_back(it->second.vertex->point(), &*it);
    }
  }
  // Walked in the Hilbert order of their points: one walk after another through much the
  // same cells, still in memory.
  CGAL::hilbert_sort(seen.begin(), seen.end(),
                     CGAL::Spatial_sort_traits_adapter_3<K, CGAL::First_of_pair_property_map<std::pair<Point, Held*>>>());
  if (seen.empty()) return refused;   // nothing changed: no new version
  // Appended in ascending order to the lists of the cells they cross. (Walking them on two
  // threads, as they only read the triangulation, gained nothing measurable on the 2-core
  // machines here: docs/carving.md.)
  std::vector<Cell> changed;
  for (const auto& [p, held] : seen) {
    const auto r = static_cast<uint32_t>(m.rays.size());
    m.rays.push_back({held->first, origin, to_eigen(p), true});
    held->second.rays.push_back(r);
    m.walk(r, changed, Impl::Walk::First);
  }
  m.finish_event(changed);
  return refused;
}

std::expected<void, std::string> Carver::remove_point(uint32_t id) {
  auto& m = *impl_;
  auto it = m.points.find(id);
  if (it == m.points.end()) {
    ++m.counters.refused_points;
    return std::unexpected(fmt::format("carve: remove point {}: no such point", id));
  }
  std::vector<Cell> touched;
  // Its own rays go first, along their whole length.
  for (uint32_t r : it->second.rays) {
    m.unwalk(r, touched);
    m.rays[r].alive = false;
  }
  const Vertex v = it->second.vertex;
  m.remove(v, touched);
  m.points.erase(id);
  m.finish_event(touched);
  return {};
}

std::expected<void, std::string> Carver::move_point(uint32_t id, const Eigen::Vector3d& p) {
  auto& m = *impl_;
  auto it = m.points.find(id);
  if (it == m.points.end()) {
    ++m.counters.refused_points;
    return std::unexpected(fmt::format("carve: move point {}: no such point", id));
  }
  if (!m.inside(p)) {
    ++m.counters.refused_points;
    return std::unexpected(fmt::format("carve: move point {}: ({:.3f}, {:.3f}, {:.3f}) is outside the working volume",
                                       id, p.x(), p.y(), p.z()));
  }
  DT::Locate_type lt;
  int li, lj;
  const Cell c = m.dt.locate(to_cgal(p), lt, li, lj, m.hint);
  if (lt == DT::VERTEX && c->vertex(li) != it->second.vertex) {
    ++m.counters.refused_points;
    return std::unexpected(fmt::format("carve: move point {}: would coincide with point {}", id, c->vertex(li)->info()));
  }
  std::vector<Cell> touched;
  const std::vector<uint32_t> own = it->second.rays;
  for (uint32_t r : own) m.unwalk(r, touched);
  for (uint32_t r : own) m.rays[r].alive = false;   // not put back while the point is away
  m.remove(it->second.vertex, touched);
  m.insert(id, to_cgal(p), *m.locate_new(to_cgal(p)), touched);
  std::vector<Cell> changed;
  for (uint32_t r : own) {
    m.rays[r].alive = true;
    m.rays[r].end = p;
    m.walk(r, changed, Impl::Walk::Again);
  }
  touched.insert(touched.end(), changed.begin(), changed.end());
  m.finish_event(touched);
  return {};
}

Carver Carver::rebuilt() const {
  const auto& m = *impl_;
  Carver out(m.volume);
  auto& o = *out.impl_;
  o.reference = true;   // so the tests compare our walks with CGAL's, not with themselves
  // All points at once (CGAL sorts them spatially), then every live ray walked once.
  std::vector<std::pair<Point, uint32_t>> pts;
  for (const auto& [id, rec] : m.points) pts.emplace_back(rec.vertex->point(), id);
  o.dt.insert(pts.begin(), pts.end());
  for (auto v : o.dt.finite_vertex_handles())
    if (v->info() < kFirstBoxId) o.points[v->info()].vertex = v;
  std::vector<Cell> changed;
  for (const auto& ray : m.rays) {
    if (!ray.alive) continue;
    const auto r = static_cast<uint32_t>(o.rays.size());
    o.rays.push_back(ray);
    o.points[ray.point].rays.push_back(r);
    o.walk(r, changed, Impl::Walk::First);
  }
  for (Cell c : o.dt.finite_cell_handles()) o.refresh_facets(c);
  o.reference = false;   // from here on a carver like any other
  o.log.clear();
  o.version = 1;
  o.log_start = 1;
  return out;
}

uint64_t Carver::version() const { return impl_->version; }

CarveCounters Carver::counters() const {
  CarveCounters c = impl_->counters;
  c.points = impl_->points.size();
  c.rays = 0;
  for (const auto& r : impl_->rays) c.rays += r.alive;
  c.cells = impl_->dt.number_of_finite_cells();
  c.carved_cells = 0;
  for (Cell cell : impl_->dt.finite_cell_handles()) c.carved_cells += !cell->info().rays.empty();
  c.facets = impl_->facets.size();
  return c;
}

std::set<CellKey> Carver::carved_cells() const {
  std::set<CellKey> out;
  for (Cell c : impl_->dt.finite_cell_handles()) {
    if (c->info().rays.empty()) continue;
    CellKey k;
    for (int i = 0; i < 4; ++i) k[i] = c->vertex(i)->info();
    std::sort(k.begin(), k.end());
    out.insert(k);
  }
  return out;
}

Mesh Carver::mesh() const {
  const auto& m = *impl_;
  Mesh out;
  std::unordered_map<uint32_t, uint32_t> index;
  auto vertex = [&](uint32_t id) {
    auto [it, added] = index.emplace(id, static_cast<uint32_t>(out.vertices.size()));
    if (added) {
      out.point_ids.push_back(id);
      out.vertices.push_back(to_eigen(m.points.at(id).vertex->point()));
      out.normals.push_back(Eigen::Vector3d::Zero());
    }
    return it->second;
  };
  for (const auto& [key, t] : m.facets) {
    const std::array<uint32_t, 3> tri{vertex(t[0]), vertex(t[1]), vertex(t[2])};
    const Eigen::Vector3d n = (out.vertices[tri[1]] - out.vertices[tri[0]]).cross(out.vertices[tri[2]] - out.vertices[tri[0]]);
    for (uint32_t i : tri) out.normals[i] += n;   // area-weighted
    out.triangles.push_back(tri);
  }
  for (auto& n : out.normals)
    if (n.norm() > 0) n.normalize();
  return out;
}

MeshDelta Carver::delta_since(uint64_t v) const {
  const auto& m = *impl_;
  MeshDelta d;
  d.from = v;
  d.to = m.version;
  if (v < m.log_start || v == 0) {   // too far behind: everything, as added
    d.from = 0;
    for (const auto& [k, t] : m.facets) d.added.push_back(t);
    return d;
  }
  // For each facet the log mentions after v: its first entry says whether it was there at
  // v (a removal comes first) and as what; the facet map says what it is now.
  std::map<FacetKey, std::optional<Triangle>> before;
  for (const auto& e : m.log) {
    if (e.version <= v) continue;
    const FacetKey k = sorted(e.triangle);
    if (!before.contains(k)) before[k] = e.added ? std::nullopt : std::optional<Triangle>(e.triangle);
  }
  for (const auto& [k, was] : before) {
    auto now = m.facets.find(k);
    const bool there = now != m.facets.end();
    if (was && (!there || now->second != *was)) d.removed.push_back(*was);
    if (there && (!was || now->second != *was)) d.added.push_back(now->second);
  }
  return d;
}

std::expected<void, std::string> write_ply(const Mesh& mesh, const std::string& path) {
  std::ofstream f(path + ".tmp");
  if (!f) return std::unexpected(fmt::format("{}: cannot open for writing", path));
  f << "ply\nformat ascii 1.0\ncomment predictive display: carved surface\n";
  f << "element vertex " << mesh.vertices.size() << "\nproperty float x\nproperty float y\nproperty float z\n";
  f << "property float nx\nproperty float ny\nproperty float nz\n";
  f << "element face " << mesh.triangles.size() << "\nproperty list uchar int vertex_indices\nend_header\n";
  for (size_t i = 0; i < mesh.vertices.size(); ++i) {
    const auto& v = mesh.vertices[i];
    const auto& n = mesh.normals[i];
    f << fmt::format("{:.6f} {:.6f} {:.6f} {:.5f} {:.5f} {:.5f}\n", v.x(), v.y(), v.z(), n.x(), n.y(), n.z());
  }
  for (const auto& t : mesh.triangles) f << fmt::format("3 {} {} {}\n", t[0], t[1], t[2]);
  f.close();
  if (!f) return std::unexpected(fmt::format("{}: write failed (disk full?)", path));
  if (std::rename((path + ".tmp").c_str(), path.c_str()) != 0)
    return std::unexpected(fmt::format("{}: cannot replace the file", path));
  return {};
}

std::expected<void, std::string> write_obj(const Mesh& mesh, const std::string& path) {
  std::ofstream f(path + ".tmp");
  if (!f) return std::unexpected(fmt::format("{}: cannot open for writing", path));
  f << "# predictive display: carved surface\n";
  for (const auto& v : mesh.vertices) f << fmt::format("v {:.6f} {:.6f} {:.6f}\n", v.x(), v.y(), v.z());
  for (const auto& n : mesh.normals) f << fmt::format("vn {:.5f} {:.5f} {:.5f}\n", n.x(), n.y(), n.z());
  for (const auto& t : mesh.triangles)
    f << fmt::format("f {0}//{0} {1}//{1} {2}//{2}\n", t[0] + 1, t[1] + 1, t[2] + 1);
  f.close();
  if (!f) return std::unexpected(fmt::format("{}: write failed (disk full?)", path));
  if (std::rename((path + ".tmp").c_str(), path.c_str()) != 0)
    return std::unexpected(fmt::format("{}: cannot replace the file", path));
  return {};
}

}  // namespace pd::carve
