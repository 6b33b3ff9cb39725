// libFuzzer target: the console's model replica (core/site/model_sync.h) fed sequences of
// model updates. Input: a mode byte, then
//  - mode bit 0 clear: records of a 2-byte length (little-endian) and that many bytes, each
//    decoded as a link envelope (link::decode, as the console receives them); every model
//    update among them goes to ModelReplica::apply, in order (a record of length 0 clears the
//    replica, as for a restarted remote);
//  - mode bit 0 set: a script of changes to a model (points, keyframes, mesh vertices and
//    facets added, moved, removed, some not finite; updates published, lost, resyncs) that a
//    ModelPublisher with small per-update bounds diffs into updates, carried through
//    link::encode/decode to the replica.
// Properties:
//  - the replica never crashes; an update it refuses changes nothing (the same model, the
//    same version) and leaves it waiting for a snapshot;
//  - an update it applies leaves it holding exactly what a plain reading of the updates
//    applied so far says: the same points, keyframes (ids, poses, an image of the stated size
//    with the pixels sent), mesh vertices, and facets, every one of them on vertices it has;
//  - (script) the replica takes every update the publisher sends, but for one after a lost
//    update, and the snapshot after the resync brings it back; whenever the publisher holds
//    nothing back, the replica's model is the source's, within the publisher's thresholds.
// Seeds (PD_FUZZ_SEEDS=DIR): envelope sequences made by ModelPublisher (snapshot, deltas,
// removals, a resync), and scripts.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <map>
#include <set>
#include <string>
#include <vector>

#include "core/link/codec.h"
#include "core/site/model_sync.h"
#include "tests/fuzz/fuzz_support.h"

namespace {

using namespace pd;
using site::VertexTriple;

// What the updates applied so far say the replica holds.
struct Shadow {
  struct Keyframe {
    uint32_t width = 0, height = 0;
    geo::Pose pose;
    bool raw = false;
    std::string pixels;   // when sent raw
  };
  std::map<uint32_t, Eigen::Vector3f> points;
  std::map<uint32_t, Keyframe> keyframes;
  std::map<uint32_t, Eigen::Vector3f> vertices;
  std::set<VertexTriple> facets;

  void apply(const link::msg::ModelUpdate& u) {
    if (u.snapshot()) *this = {};
    for (uint32_t id : u.points_removed()) points.erase(id);
    for (int i = 0; i < u.point_ids_size(); ++i)
      points[u.point_ids(i)] = {u.point_xyz(3 * i), u.point_xyz(3 * i + 1), u.point_xyz(3 * i + 2)};
    for (const auto& f : u.keyframes_added()) {
      Keyframe k{f.intrinsics().width(), f.intrinsics().height(), link::from_msg(f.camera_pose()),
                 f.encoding() == link::msg::CameraFrame::RAW_RGB8, {}};
      if (k.raw) k.pixels = f.data();
      keyframes[f.sequence()] = k;
    }
    for (const auto& m : u.keyframes_moved()) keyframes[m.id()].pose = link::from_msg(m.pose());
    for (uint32_t id : u.keyframes_removed()) keyframes.erase(id);
    for (uint32_t id : u.mesh_vertices_removed()) vertices.erase(id);
    for (int i = 0; i < u.mesh_vertex_ids_size(); ++i)
      vertices[u.mesh_vertex_ids(i)] = {u.mesh_vertex_xyz(3 * i), u.mesh_vertex_xyz(3 * i + 1), u.mesh_vertex_xyz(3 * i + 2)};
    for (int i = 0; i + 2 < u.facets_removed_size(); i += 3)
      facets.erase(site::canonical_facet({u.facets_removed(i), u.facets_removed(i + 1), u.facets_removed(i + 2)}));
    for (int i = 0; i + 2 < u.facets_added_size(); i += 3)
      facets.insert(site::canonical_facet({u.facets_added(i), u.facets_added(i + 1), u.facets_added(i + 2)}));
  }
};

bool same_point(const geo::Vec3& a, const Eigen::Vector3f& b) { return a == b.cast<double>(); }

// The replica's model against the shadow.
void check_model(const site::ModelReplica& r, const Shadow& s) {
  const auto m = r.model();
  PD_FUZZ_CHECK(m != nullptr, "a model once an update applied");
  PD_FUZZ_CHECK(m->version == r.version(), "the model's version");
  for (const auto& t : s.facets)
    for (uint32_t id : t) PD_FUZZ_CHECK(s.vertices.contains(id), "facets name only vertices it has");
  // Points (the model has no ids: compare the positions as multisets).
  PD_FUZZ_CHECK(m->points.size() == s.points.size(), "the points");
  std::multiset<std::tuple<double, double, double>> want, got;
  for (const auto& [id, x] : s.points) want.emplace(x.x(), x.y(), x.z());
  for (const auto& x : m->points) got.emplace(x.x(), x.y(), x.z());
  PD_FUZZ_CHECK(want == got, "the points' positions");
  // Mesh vertices in id order; facets through them.
  PD_FUZZ_CHECK(m->mesh_vertices.size() == s.vertices.size(), "the mesh vertices");
  std::vector<uint32_t> ids;
  size_t i = 0;
  for (const auto& [id, v] : s.vertices) {
    PD_FUZZ_CHECK(m->mesh_vertices[i++] == v, "a mesh vertex's position");
    ids.push_back(id);
  }
  PD_FUZZ_CHECK(m->mesh_triangles.size() == s.facets.size(), "the facets");
  std::set<VertexTriple> facets;
  for (const auto& t : m->mesh_triangles) {
    for (uint32_t k : t) PD_FUZZ_CHECK(k < m->mesh_vertices.size(), "a triangle indexes the mesh's vertices");
    facets.insert(site::canonical_facet({ids[t[0]], ids[t[1]], ids[t[2]]}));
  }
  PD_FUZZ_CHECK(facets == s.facets, "the facets' vertices and orientation");
  // Keyframes in id order.
  PD_FUZZ_CHECK(m->keyframes.size() == s.keyframes.size() && m->keyframe_capture_times.size() == s.keyframes.size(),
                "the keyframes");
  i = 0;
  for (const auto& [id, k] : s.keyframes) {
    const auto& v = m->keyframes[i++];
    PD_FUZZ_CHECK(v.id == id, "a keyframe's id");
    PD_FUZZ_CHECK(v.rgb.type() == CV_8UC3 && v.rgb.cols == static_cast<int>(k.width) &&
                      v.rgb.rows == static_cast<int>(k.height) && v.intrinsics.width == static_cast<int>(k.width) &&
                      v.intrinsics.height == static_cast<int>(k.height),
                  "keyframe images have their stated size");
    PD_FUZZ_CHECK(v.T_world_camera.matrix() == k.pose.matrix(), "a keyframe's pose");
    if (k.raw)
      PD_FUZZ_CHECK(v.rgb.isContinuous() && k.pixels.size() == v.rgb.total() * 3 &&
                        std::memcmp(k.pixels.data(), v.rgb.data, k.pixels.size()) == 0,
                    "a keyframe's pixels as sent");
  }
}

// Applies one update to the replica and the shadow; checks the outcome.
bool deliver(site::ModelReplica& r, Shadow& s, const link::msg::ModelUpdate& u) {
  const auto before = r.model();
  const uint64_t version = r.version();
  const auto c = r.counters();
  auto ok = r.apply(u);
  const auto& d = r.counters();
  PD_FUZZ_CHECK(d.updates + d.refused + d.ignored == c.updates + c.refused + c.ignored + 1, "every update counted once");
  if (!ok) {
    PD_FUZZ_CHECK(!ok.error().empty(), "a refusal says why");
    PD_FUZZ_CHECK(r.model() == before && r.version() == version, "a refused update changes nothing");
    PD_FUZZ_CHECK(r.resync_due(), "a refused update asks for a snapshot");
    return false;
  }
  PD_FUZZ_CHECK(!r.resync_due() && r.version() == u.version(), "an applied update is the version it says");
  s.apply(u);
  check_model(r, s);
  return true;
}

// ---- Mode 0: envelopes as they come from the link.

void run_envelopes(const uint8_t* data, size_t size) {
  site::ModelReplica r;
  Shadow s;
  size_t at = 0;
  while (at + 2 <= size) {
    const size_t n = std::min<size_t>(data[at] | (size_t{data[at + 1]} << 8), size - at - 2);
    at += 2;
    if (n == 0) {
      r.clear();
      s = {};
      PD_FUZZ_CHECK(!r.model() && r.resync_due(), "a cleared replica holds nothing");
      continue;
    }
    auto e = link::decode({reinterpret_cast<const char*>(data + at), n});
    at += n;
    if (e && e->has_model_update()) deliver(r, s, e->model_update());
  }
}

// ---- Mode 1: a source model changed by a script, published, carried, applied.

struct Source {
  std::map<uint32_t, geo::Vec3> points;
  std::map<uint32_t, site::ModelContent::Keyframe> keyframes;
  std::map<uint32_t, geo::Vec3> vertices;
  std::set<VertexTriple> facets;   // as given (not necessarily canonical, nor on vertices it has)
  uint64_t version = 0;
  site::ModelContent content() const {
    site::ModelContent c;
    c.version = version;
    c.points.assign(points.begin(), points.end());
    c.keyframes.reserve(keyframes.size());
    for (const auto& [id, k] : keyframes) c.keyframes.push_back(k);
    c.mesh_vertices.assign(vertices.begin(), vertices.end());
    c.facets.assign(facets.begin(), facets.end());
    return c;
  }
};

constexpr double kPointMove = 0.001, kPoseMove = 0.0005, kPoseTurn = 0.001;
constexpr size_t kMaxScript = 512;   // steps: longer scripts find little more, at a fraction of the speed

bool sendable_keyframe(const site::ModelContent::Keyframe& k) {
  return link::is_rigid_pose(link::to_msg(k.T_world_camera)) && link::is_plausible_camera(k.camera);
}

// Whenever the publisher holds nothing back: the replica's model is the source's.
void check_settled(const site::ModelReplica& r, const Source& src) {
  const auto m = r.model();
  PD_FUZZ_CHECK(m != nullptr, "settled: a model");
  std::vector<geo::Vec3> want;
  for (const auto& [id, x] : src.points)
    if (x.cast<float>().allFinite()) want.push_back(x);
  PD_FUZZ_CHECK(m->points.size() == want.size(), "settled: the source's points");
  for (const auto& x : m->points) {
    bool near = false;
    for (const auto& w : want) near |= (x - w).norm() <= kPointMove + 1e-5;
    PD_FUZZ_CHECK(near, "settled: every point near the source's");
  }
  for (const auto& w : want) {
    bool near = false;
    for (const auto& x : m->points) near |= (x - w).norm() <= kPointMove + 1e-5;
    PD_FUZZ_CHECK(near, "settled: every source point near one of the replica's");
  }
  std::vector<uint32_t> ids;
  for (const auto& [id, x] : src.vertices)
    if (x.cast<float>().allFinite()) ids.push_back(id);
  PD_FUZZ_CHECK(m->mesh_vertices.size() == ids.size(), "settled: the source's mesh vertices");
  for (size_t i = 0; i < ids.size(); ++i)
    PD_FUZZ_CHECK(m->mesh_vertices[i] == src.vertices.at(ids[i]).cast<float>(), "settled: a mesh vertex where the source has it");
  std::set<VertexTriple> want_facets, got_facets;
  const std::set<uint32_t> have(ids.begin(), ids.end());
  for (const auto& t : src.facets)
    if (have.contains(t[0]) && have.contains(t[1]) && have.contains(t[2])) want_facets.insert(site::canonical_facet(t));
  for (const auto& t : m->mesh_triangles) got_facets.insert(site::canonical_facet({ids[t[0]], ids[t[1]], ids[t[2]]}));
  PD_FUZZ_CHECK(want_facets == got_facets, "settled: the source's facets on the vertices sent");
  size_t i = 0;
  for (const auto& [id, k] : src.keyframes) {
    if (!sendable_keyframe(k)) continue;
    PD_FUZZ_CHECK(i < m->keyframes.size() && m->keyframes[i].id == id, "settled: the source's keyframes");
    const auto& v = m->keyframes[i++];
    const geo::Pose d = v.T_world_camera.inverse() * k.T_world_camera;
    PD_FUZZ_CHECK(d.translation().norm() <= kPoseMove + 1e-9 && Eigen::AngleAxisd(d.linear()).angle() <= kPoseTurn + 1e-9,
                  "settled: a keyframe's pose within the thresholds");
    PD_FUZZ_CHECK(v.rgb.size() == k.rgb.size() && std::memcmp(v.rgb.data, k.rgb.data, k.rgb.total() * 3) == 0,
                  "settled: a keyframe's image");
  }
  PD_FUZZ_CHECK(i == m->keyframes.size(), "settled: no keyframe the source does not have");
}

class Script {
 public:
  Script(const uint8_t* d, size_t n) : d_(d), n_(n) {}
  bool more() const { return at_ < n_; }
  uint8_t byte() { return at_ < n_ ? d_[at_++] : 0; }
  double coord() { return (static_cast<int>(byte()) - 128) / 256.0; }
  uint32_t id(uint32_t span) { return byte() % span + 1; }

 private:
  const uint8_t* d_;
  size_t n_, at_ = 0;
};

void run_script(const uint8_t* data, size_t size) {
  site::ModelPublisherConfig config;
  config.keyframes_per_update = 2;
  config.max_update_bytes = 16 * 6;   // 6 points, mesh vertices or facets an update
  config.jpeg_quality = 0;            // raw: the images compare exactly
  config.point_move_m = kPointMove, config.pose_move_m = kPoseMove, config.pose_turn_rad = kPoseTurn;
  site::ModelPublisher pub(config);
  site::ModelReplica r;
  Shadow s;
  Source src;
  Script in(data, size);
  bool gap = false;   // an update was lost since the replica last took one
  uint64_t sequence = 0;
  uint32_t next_keyframe = 1;
  auto publish = [&](bool lose) {
    auto u = pub.update(src.content());
    if (u) {
      link::msg::Envelope e;
      e.set_schema_version(link::kSchemaVersion);
      e.set_sequence(++sequence);
      *e.mutable_model_update() = *u;
      auto back = link::decode(link::encode(e));
      PD_FUZZ_CHECK(back && back->has_model_update(), "an update survives the link's codec");
      if (lose) {
        gap = true;
      } else if (deliver(r, s, back->model_update())) {
        gap = false;
      } else {
        PD_FUZZ_CHECK(gap || !r.model(), "the replica takes every update the publisher sends");
        pub.reset();   // the console asks for a resync: the next update is a snapshot
      }
    }
    if (!gap && !pub.pending() && r.model()) check_settled(r, src);
  };
  while (in.more()) {
    const uint8_t op = in.byte();
    ++src.version;
    switch (op % 13) {
      case 0: {   // a point added or moved (a little or a lot)
        const uint32_t id = in.id(24);
        src.points[id] = {in.coord(), in.coord(), in.coord() + (op & 0x80 ? 0.0005 : 0.0)};
        break;
      }
      case 1:
        src.points.erase(in.id(24));
        break;
      case 2: {   // a new keyframe (ids are never reused, images never change), sometimes one
                  // the publisher must not send
        if (src.keyframes.size() >= 6) break;
        site::ModelContent::Keyframe k;
        k.id = next_keyframe++;
        const int w = in.byte() % 6 + 1, h = in.byte() % 5 + 1;
        k.camera.width = w, k.camera.height = h;
        k.camera.fx = k.camera.fy = 10, k.camera.cx = w / 2.0, k.camera.cy = h / 2.0;
        if (op & 0x80) k.camera.fx = std::nan("");
        k.capture_time = TimePoint(std::chrono::milliseconds(in.byte()));
        k.T_world_camera = geo::look_at({in.coord(), in.coord(), 0.6}, {0, 0, 0}, {0, -1, 0});
        if (op & 0x40) k.T_world_camera.translation().x() = std::nan("");
        k.rgb.create(h, w, CV_8UC3);
        const uint8_t fill = in.byte();
        for (size_t p = 0; p < k.rgb.total() * 3; ++p) k.rgb.data[p] = static_cast<uint8_t>(fill + p);
        src.keyframes[k.id] = k;
        break;
      }
      case 3: {   // a keyframe refined, by a little or a lot
        auto it = src.keyframes.find(next_keyframe - in.id(6));
        const double step = (op & 0x80) ? 0.0001 : 0.01;
        if (it != src.keyframes.end()) it->second.T_world_camera.translation().x() += step;
        break;
      }
      case 4:
        src.keyframes.erase(next_keyframe - in.id(6));
        break;
      case 5: {   // a mesh vertex added or moved; sometimes not finite
        const uint32_t id = in.id(12);
        src.vertices[id] = {in.coord(), in.coord(), (op & 0x80) ? std::nan("") : in.coord()};
        break;
      }
      case 6:
        src.vertices.erase(in.id(12));
        break;
      case 7: {   // a facet, on any ids
        const uint32_t a = in.id(12), b = in.id(12), c = in.id(12);
        src.facets.insert({a, b, c});
        break;
      }
      case 8:
        if (!src.facets.empty()) src.facets.erase(std::next(src.facets.begin(), in.byte() % src.facets.size()));
        break;
      case 9:
      case 10:
        publish(false);
        break;
      case 11:   // lost on the way
        publish(true);
        break;
      case 12:   // a reconnection: the publisher starts with a snapshot
        pub.reset();
        break;
    }
  }
  for (int i = 0; i < 64 && (pub.pending() || gap); ++i) {
    if (gap) pub.reset(), gap = false;
    publish(false);
  }
  // Everything the source has, once nothing is held back.
  publish(false);
}

// ---- Seeds.

std::vector<uint8_t> record(const link::msg::ModelUpdate& u, uint64_t sequence) {
  link::msg::Envelope e;
  e.set_schema_version(link::kSchemaVersion);
  e.set_sequence(sequence);
  *e.mutable_model_update() = u;
  const std::string b = link::encode(e);
  std::vector<uint8_t> out{static_cast<uint8_t>(b.size()), static_cast<uint8_t>(b.size() >> 8)};
  out.insert(out.end(), b.begin(), b.end());
  return out;
}

void write_seeds() {
  // A source changing the way the map does, published by a publisher of the default kind
  // (JPEG images) and one of raw images; every update is a record.
  for (int quality : {0, 90}) {
    site::ModelPublisherConfig config;
    config.jpeg_quality = quality;
    config.keyframes_per_update = 1;
    site::ModelPublisher pub(config);
    Source src;
    std::vector<uint8_t> seed{0};
    uint64_t sequence = 0;
    auto step = [&] {
      ++src.version;
      if (auto u = pub.update(src.content())) {
        const auto r = record(*u, ++sequence);
        seed.insert(seed.end(), r.begin(), r.end());
      }
    };
    for (uint32_t id = 1; id <= 4; ++id) src.points[id] = {0.1 * id, 0.0, 0.5};
    for (uint32_t id = 1; id <= 2; ++id) {
      site::ModelContent::Keyframe k;
      k.id = id;
      k.camera = geo::CameraIntrinsics::elbow_camera(8, 6);
      k.T_world_camera = geo::look_at({0.05 * id, 0, 0.6}, {0, 0, 0}, {0, -1, 0});
      k.rgb = cv::Mat(6, 8, CV_8UC3, cv::Scalar(40 * id, 90, 10));
      src.keyframes[id] = k;
    }
    for (uint32_t id = 1; id <= 4; ++id) src.vertices[id] = src.points[id];
    src.facets = {{1, 2, 3}, {1, 3, 4}};
    step();   // the snapshot
    step();   // the keyframe held back
    src.points[2] = {0.2, 0.1, 0.5};
    src.points.erase(4);
    src.keyframes[1].T_world_camera.translation().x() += 0.01;
    step();
    src.facets.erase({1, 3, 4});
    src.vertices.erase(4);
    src.keyframes.erase(2);
    step();
    pub.reset();   // a resync
    step();
    pd::fuzz::write_seed(quality ? "seed-jpeg" : "seed-raw", seed);
  }
  // Scripts: build a model, publish, lose one, change it, publish, resync.
  pd::fuzz::write_seed("seed-script1", std::vector<uint8_t>{1,  0, 1, 100, 120, 140, 0, 2, 130, 120, 140, 5, 1, 100, 120,
                                                            140, 5, 2, 130, 120, 140, 5, 3, 130, 150, 140, 7, 0, 1, 2,
                                                            2,   0, 3, 2, 7, 130, 140, 9, 9, 11, 0, 1, 10, 10, 9,
                                                            6,   2, 8, 0, 9, 12, 9, 9});
  pd::fuzz::write_seed("seed-script2", std::vector<uint8_t>{1, 0, 5, 1, 2, 3, 0, 6, 4, 5, 6, 9, 1, 5, 9, 130, 3, 9, 4, 3, 9});
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  if (pd::fuzz::seed_dir()) {
    write_seeds();
    std::exit(0);
  }
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 1) return 0;
  if (data[0] & 1)
    run_script(data + 1, std::min<size_t>(size - 1, kMaxScript));
  else
    run_envelopes(data + 1, size - 1);
  return 0;
}
