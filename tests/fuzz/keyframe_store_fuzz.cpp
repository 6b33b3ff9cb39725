// libFuzzer target: a keyframe store's folder holding a fuzzed index (index.pdki) and/or a
// fuzzed keyframe file, opened by KeyframeStore::open as a restarted site opens it, then
// every keyframe it lists read back with get(). Input:
//   byte 0: bit 0 an index, bit 1 fix the index's length and CRC, bit 2 a keyframe file,
//           bit 3 fix its length and CRC, bits 4-5 the keyframe file's name
//           (kf-00000001.pdkf, kf-00000002.pdkf, kf-00000001.pdkf.tmp, kf-1.pdkf);
//   bytes 1-2: the index's length (little-endian), then the index, then the keyframe file.
// ("Fix" makes the checked header match the fuzzed payload, so the parser behind it is reached.)
// Properties:
//  - open fails with a message, changing nothing but the leftover *.tmp it removes, or
//    succeeds; no file is ever deleted but a *.tmp (a keyframe file that is not intact is
//    renamed *.bad, which is allowed);
//  - every keyframe get() returns is the one asked for, an RGB image of its camera's size at
//    the index's pose;
//  - a folder that opened opens again, the same; a keyframe put into it is there after the next open.
// Seeds (PD_FUZZ_SEEDS=DIR): folders written by KeyframeStore::put.
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <map>
#include <set>

#include "core/store/keyframe_store.h"
#include "tests/fuzz/fuzz_support.h"

namespace {

using namespace pd;
namespace fs = std::filesystem;

const char* const kNames[] = {"kf-00000001.pdkf", "kf-00000002.pdkf", "kf-00000001.pdkf.tmp", "kf-1.pdkf"};

std::set<std::string> listing(const fs::path& dir) {
  std::set<std::string> out;
  for (const auto& e : fs::directory_iterator(dir)) out.insert(e.path().filename().string());
  return out;
}

store::StoredKeyframe keyframe(uint32_t id, int w, int h) {
  store::StoredKeyframe k;
  k.id = id;
  k.capture_ns = 1000 * id;
  k.camera = geo::CameraIntrinsics::elbow_camera(w, h);
  k.T_world_camera = geo::look_at({0.01 * id, 0, 0.6}, {0, 0, 0}, {0, -1, 0});
  k.rgb = cv::Mat(h, w, CV_8UC3, cv::Scalar(10 * id, 20, 30));
  return k;
}

void write_seeds() {
  const fs::path dir = pd::fuzz::scratch() / "seed";
  int n = 0;
  auto pack = [&](uint8_t flags, const std::vector<uint8_t>& index, const std::vector<uint8_t>& kf) {
    std::vector<uint8_t> seed{flags, static_cast<uint8_t>(index.size()), static_cast<uint8_t>(index.size() >> 8)};
    seed.insert(seed.end(), index.begin(), index.end());
    seed.insert(seed.end(), kf.begin(), kf.end());
    pd::fuzz::write_seed("seed" + std::to_string(++n), seed);
  };
  fs::remove_all(dir);
  auto s = store::KeyframeStore::open({dir.string(), 1 << 20});
  if (!s || !(*s)->put(keyframe(1, 4, 3)) || !(*s)->update_pose(1, geo::look_at({0, 0.02, 0.6}, {0, 0, 0}, {0, -1, 0}))) {
    std::fprintf(stderr, "keyframe_store_fuzz: cannot write the seed store\n");
    std::exit(1);
  }
  const auto index = pd::fuzz::read_bytes(dir / "index.pdki");
  const auto kf = pd::fuzz::read_bytes(dir / kNames[0]);
  pack(0x01 | 0x04, index, kf);          // as stored: listed and present
  pack(0x04, {}, kf);                    // an orphan the open adopts
  pack(0x01 | 0x02 | 0x04 | 0x08, index, kf);
  pack(0x01 | 0x02, index, {});          // listed but missing
  pack(0x04 | 0x10, {}, kf);             // an orphan under another id's name: renamed *.bad
  pack(0x04 | 0x20, {}, kf);             // a leftover temporary file: removed
  fs::remove_all(dir);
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
  if (size < 3) return 0;
  const uint8_t flags = data[0];
  const size_t n = std::min<size_t>(data[1] | (size_t{data[2]} << 8), size - 3);
  std::vector<uint8_t> index(data + 3, data + 3 + n), kf(data + 3 + n, data + size);
  if (flags & 0x02) pd::fuzz::fix_checked_header(index);
  if (flags & 0x08) pd::fuzz::fix_checked_header(kf);

  static const fs::path dir = pd::fuzz::scratch() / "store";
  fs::remove_all(dir);
  fs::create_directories(dir);
  if (flags & 0x01) pd::fuzz::write_bytes(dir / "index.pdki", index);
  if (flags & 0x04) pd::fuzz::write_bytes(dir / kNames[(flags >> 4) & 3], kf);
  const auto before = listing(dir);

  const size_t quota = (flags & 0x40) ? 1 : size_t{64} << 20;
  auto s = store::KeyframeStore::open({dir.string(), quota});
  const auto after = listing(dir);
  for (const auto& f : before) {
    if (after.contains(f) || f.ends_with(".tmp")) continue;
    PD_FUZZ_CHECK(f.ends_with(".pdkf") && after.contains(f + ".bad"), "no file is deleted (only *.tmp; *.pdkf renamed *.bad)");
  }
  for (const auto& f : after)
    PD_FUZZ_CHECK(before.contains(f) || f == "index.pdki" || f.ends_with(".pdkf.bad"), "no file appears but the index and *.bad");
  if (!s) {
    PD_FUZZ_CHECK(!s.error().empty(), "a refusal says why");
    std::set<std::string> kept;
    for (const auto& f : before)
      if (!f.ends_with(".tmp")) kept.insert(f);
    PD_FUZZ_CHECK(after == kept, "a refused open changes nothing");
    return 0;
  }
  auto& store = **s;
  const auto ids = store.ids();
  std::map<uint32_t, bool> readable;
  for (uint32_t id : ids) {
    auto k = store.get(id);
    readable[id] = k.has_value();
    if (!k) {
      PD_FUZZ_CHECK(!k.error().empty(), "a failed get says why");
      continue;
    }
    const auto& kk = **k;
    PD_FUZZ_CHECK(kk.id == id, "get returns the keyframe asked for");
    PD_FUZZ_CHECK(kk.rgb.type() == CV_8UC3 && kk.rgb.cols == kk.camera.width && kk.rgb.rows == kk.camera.height,
                  "an RGB image of its camera's size");
    PD_FUZZ_CHECK(store.pose(id) && kk.T_world_camera.matrix() == store.pose(id)->matrix(), "at the index's pose");
  }
  PD_FUZZ_CHECK(store.in_memory().size() <= 1 || store.memory_bytes() <= quota, "within the memory quota");

  // What opened opens again, the same; a keyframe put now is there after the next open.
  auto again = store::KeyframeStore::open({dir.string(), quota});
  if (!again) std::fprintf(stderr, "reopen: %s\n", again.error().c_str());
  PD_FUZZ_CHECK(again.has_value(), "a store that opened opens again");
  PD_FUZZ_CHECK((*again)->ids() == ids && (*again)->counters().adopted == 0 && (*again)->counters().unreadable == 0,
                "the same keyframes, nothing more to adopt or put aside");
  uint32_t fresh = 1;
  while (store.pose(fresh)) ++fresh;
  auto put = (*again)->put(keyframe(fresh, 2, 2));
  if (!put) std::fprintf(stderr, "put: %s\n", put.error().c_str());
  PD_FUZZ_CHECK(put.has_value(), "a keyframe can be put into a store that opened");
  again->reset();
  auto third = store::KeyframeStore::open({dir.string(), quota});
  PD_FUZZ_CHECK(third.has_value(), "a store opens after a put");
  auto k = (*third)->get(fresh);
  PD_FUZZ_CHECK(k.has_value() && (**k).rgb.cols == 2, "the keyframe put is there");
  for (uint32_t id : ids) PD_FUZZ_CHECK((*third)->get(id).has_value() == readable[id], "the others as they were");
  return 0;
}
