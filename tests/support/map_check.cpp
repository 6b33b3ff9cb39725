// map_check MAP [KEYFRAME_DIR]: reads a remote site's map as pd-remote does at start (the
// file, its keyframes' images from the keyframe store) and prints "ok K P id id ...": K
// keyframes, P points, then the keyframe ids. Exit 1 with the reason when it does not read.
// The kill test's oracle: every keyframe pd-remote reported stored must be listed.
#include <cstdio>
#include <exception>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "core/recon/map_file.h"
#include "core/store/keyframe_store.h"

int main(int argc, char** argv) try {
  if (argc < 2 || argc > 3) {
    std::fprintf(stderr, "usage: map_check MAP [KEYFRAME_DIR]\n");
    return 2;
  }
  const std::string map = argv[1];
  auto store = pd::store::KeyframeStore::open({argc == 3 ? argv[2] : map + ".keyframes"});
  if (!store) {
    std::fprintf(stderr, "map_check: %s\n", store.error().c_str());
    return 1;
  }
  pd::recon::KeyframeImages images;
  images.fetch = [&](pd::recon::KeyframeId id) -> std::expected<cv::Mat, std::string> {
    auto k = (*store)->get(id);
    if (!k) return std::unexpected(k.error());
    return (*k)->rgb;
  };
  auto m = pd::recon::read_map(map, &images);
  if (!m) {
    std::fprintf(stderr, "map_check: %s\n", m.error().c_str());
    return 1;
  }
  std::vector<uint32_t> ids;
  for (const auto& k : m->keyframes()) ids.push_back(k.id());
  std::printf("%s\n", fmt::format("ok {} {} {}", ids.size(), m->points().size(), fmt::join(ids, " ")).c_str());
  return 0;
} catch (const std::exception& e) {
  std::fprintf(stderr, "map_check: %s\n", e.what());
  return 1;
}
