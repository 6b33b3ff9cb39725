// libFuzzer target: arbitrary bytes as a map file (`pd-sim --load-map`, the remote's saved
// map), read by read_map from a file. Input: one mode byte, then the file. Mode bit 0 set:
// the header's length and CRC-32 are made to match the fuzzed payload first, so that the
// parser behind the check is reached (magic and version stay as fuzzed). Properties:
//  - read_map fails with a message, or returns a map that is consistent: every feature that
//    names a point is one of that point's observations and every observation names a feature
//    of a keyframe that names the point back; keyframe images have their camera's size;
//  - what it returns, written again by write_map, reads back to the same map.
// Seeds (PD_FUZZ_SEEDS=DIR): small maps made by write_map, in both modes.
#include <cstddef>
#include <cstdint>
#include <map>
#include <set>
#include <tuple>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "core/recon/map_file.h"
#include "tests/fuzz/fuzz_support.h"

namespace {

using namespace pd;
using namespace pd::recon;

geo::Pose camera_at(const geo::Vec3& eye) { return geo::look_at(eye, {0, 0, 0}, {0, -1, 0}); }

// As the unit test makes it (tests/unit/recon_test.cpp, small_map), `grey` with 1-channel images.
Map small_map(int keyframes, bool grey) {
  Map m;
  for (KeyframeId id = 1; id <= static_cast<KeyframeId>(keyframes); ++id) {
    auto img = std::make_shared<KeyframeImage>();
    img->id = id;
    img->capture_time = TimePoint(std::chrono::milliseconds(100 * id));
    img->camera = geo::CameraIntrinsics::elbow_camera(8, 6);
    img->rgb = cv::Mat(6, 8, CV_8UC3, cv::Scalar(10 * id, 20, 30));
    img->rgb.at<cv::Vec3b>(1, 2) = cv::Vec3b(200, 100, 50);
    cv::cvtColor(img->rgb, img->grey, cv::COLOR_RGB2GRAY);
    if (grey) img->rgb = img->grey;
    img->features.pixels = {{1, 2}, {3, 4}};
    img->features.normalized = {{0.1, 0.2}, {0.3, 0.4}};
    img->features.descriptors = {Descriptor{1, 2, 3, 4}, Descriptor{5, 6, 7, 8}};
    img->features.octave = {0, 1};
    img->T_world_prior = camera_at({0.01 * id, 0, 0.6});
    Keyframe kf;
    kf.image = img;
    kf.T_world_camera = camera_at({0.01 * id, 0.001, 0.6});
    kf.point_of = {0, 0};
    kf.median_depth = 0.6;
    m.add_keyframe(kf);
  }
  if (keyframes >= 2) {
    m.add_point({0.1, 0.2, 0.3}, Descriptor{9, 9, 9, 9}, {{1, 0}, {2, 1}});
    m.add_point({-0.1, 0.2, 0.3}, Descriptor{7, 7, 7, 7}, {{1, 1}});
  }
  return m;
}

bool same_image(const cv::Mat& a, const cv::Mat& b) {
  return a.type() == b.type() && a.size() == b.size() && (a.empty() || cv::countNonZero(
      (a.reshape(1) != b.reshape(1))) == 0);
}

void check_consistent(const Map& m) {
  std::set<std::tuple<KeyframeId, int, PointId>> named;   // features naming a point
  for (const auto& k : m.keyframes()) {
    const KeyframeImage& img = *k.image;
    PD_FUZZ_CHECK(img.rgb.cols == img.camera.width && img.rgb.rows == img.camera.height, "image of its camera's size");
    PD_FUZZ_CHECK(img.rgb.depth() == CV_8U && (img.rgb.channels() == 1 || img.rgb.channels() == 3), "8-bit image");
    PD_FUZZ_CHECK(img.grey.size() == img.rgb.size() && img.grey.type() == CV_8UC1, "grey image beside it");
    PD_FUZZ_CHECK(k.point_of.size() == img.features.size() && img.features.descriptors.size() == img.features.size() &&
                      img.features.normalized.size() == img.features.size() && img.features.octave.size() == img.features.size(),
                  "one entry per feature");
    PD_FUZZ_CHECK(m.keyframe(k.id()) == &k, "keyframe found by its id");
    for (size_t i = 0; i < k.point_of.size(); ++i)
      if (k.point_of[i]) named.emplace(k.id(), static_cast<int>(i), k.point_of[i]);
  }
  std::set<std::tuple<KeyframeId, int, PointId>> observed;
  for (const auto& [id, p] : m.points()) {
    PD_FUZZ_CHECK(id != 0 && p.id == id, "point id");
    PD_FUZZ_CHECK(p.X.allFinite(), "finite point");
    for (const auto& o : p.observations) observed.emplace(o.keyframe, o.feature, id);
  }
  PD_FUZZ_CHECK(named == observed, "features and observations agree");
}

void check_same(const Map& a, const Map& b) {
  PD_FUZZ_CHECK(a.last_sequence() == b.last_sequence(), "round trip: sequence");
  PD_FUZZ_CHECK(a.keyframes().size() == b.keyframes().size(), "round trip: keyframes");
  for (size_t i = 0; i < a.keyframes().size(); ++i) {
    const Keyframe &x = a.keyframes()[i], &y = b.keyframes()[i];
    const KeyframeImage &p = *x.image, &q = *y.image;
    PD_FUZZ_CHECK(x.id() == y.id() && p.capture_time == q.capture_time, "round trip: keyframe id and time");
    PD_FUZZ_CHECK(x.T_world_camera.matrix() == y.T_world_camera.matrix() &&
                      p.T_world_prior.matrix() == q.T_world_prior.matrix() && x.median_depth == y.median_depth,
                  "round trip: keyframe poses");
    const auto &c = p.camera, &d = q.camera;
    PD_FUZZ_CHECK(c.width == d.width && c.height == d.height && c.fx == d.fx && c.fy == d.fy && c.cx == d.cx &&
                      c.cy == d.cy && c.k1 == d.k1 && c.k2 == d.k2 && c.p1 == d.p1 && c.p2 == d.p2 && c.k3 == d.k3,
                  "round trip: camera");
    PD_FUZZ_CHECK(x.point_of == y.point_of && p.features.pixels == q.features.pixels &&
                      p.features.normalized == q.features.normalized && p.features.descriptors == q.features.descriptors &&
                      p.features.octave == q.features.octave,
                  "round trip: features");
    PD_FUZZ_CHECK(same_image(p.rgb, q.rgb), "round trip: image");
  }
  PD_FUZZ_CHECK(a.points().size() == b.points().size(), "round trip: points");
  for (const auto& [id, p] : a.points()) {
    const auto it = b.points().find(id);
    PD_FUZZ_CHECK(it != b.points().end() && it->second.X == p.X && it->second.descriptor == p.descriptor,
                  "round trip: point");
    PD_FUZZ_CHECK(it->second.observations.size() == p.observations.size(), "round trip: observations");
    for (size_t j = 0; j < p.observations.size(); ++j)
      PD_FUZZ_CHECK(it->second.observations[j].keyframe == p.observations[j].keyframe &&
                        it->second.observations[j].feature == p.observations[j].feature,
                    "round trip: observation");
  }
}

void write_seeds() {
  const auto path = (pd::fuzz::scratch() / "seed.map").string();
  int n = 0;
  for (const auto& [keyframes, grey] : {std::pair{2, false}, std::pair{1, true}, std::pair{0, false}}) {
    if (auto w = write_map(small_map(keyframes, grey), path); !w) {
      std::fprintf(stderr, "map_file_fuzz: cannot write a seed map: %s\n", w.error().c_str());
      std::exit(1);
    }
    const auto file = pd::fuzz::read_bytes(path);
    for (uint8_t mode : {0, 1}) {
      std::vector<uint8_t> seed{mode};
      seed.insert(seed.end(), file.begin(), file.end());
      pd::fuzz::write_seed("seed" + std::to_string(++n), seed);
    }
  }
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
  std::vector<uint8_t> file(data + 1, data + size);
  if (data[0] & 1) pd::fuzz::fix_checked_header(file);
  static const std::string path = (pd::fuzz::scratch() / "fuzzed.map").string();
  static const std::string again = (pd::fuzz::scratch() / "again.map").string();
  pd::fuzz::write_bytes(path, file);
  auto m = read_map(path);
  if (!m) {
    PD_FUZZ_CHECK(!m.error().empty(), "a refusal says why");
    return 0;
  }
  check_consistent(*m);
  auto w = write_map(*m, again);
  PD_FUZZ_CHECK(w.has_value(), "what was read writes again");
  auto back = read_map(again);
  if (!back) std::fprintf(stderr, "read back: %s\n", back.error().c_str());
  PD_FUZZ_CHECK(back.has_value(), "what was written reads back");
  check_same(*m, *back);
  return 0;
}
