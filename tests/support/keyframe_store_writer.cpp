// Stores patterned keyframes into a keyframe store as fast as it can and says "stored N" on
// stdout (flushed) after each put returns. A test kills it with SIGKILL at some moment and
// checks that every keyframe it reported is back, intact.
//   keyframe_store_writer DIR FIRST_ID COUNT
#include <cstdio>
#include <cstdlib>

#include "tests/support/keyframe_pattern.h"

int main(int argc, char** argv) {
  if (argc != 4) {
    std::fprintf(stderr, "usage: keyframe_store_writer DIR FIRST_ID COUNT\n");
    return 2;
  }
  auto store = pd::store::KeyframeStore::open({argv[1], 8u << 20});
  if (!store) {
    std::fprintf(stderr, "keyframe_store_writer: %s\n", store.error().c_str());
    return 1;
  }
  const auto first = static_cast<uint32_t>(std::strtoul(argv[2], nullptr, 10));
  const auto count = static_cast<uint32_t>(std::strtoul(argv[3], nullptr, 10));
  for (uint32_t id = first; id < first + count; ++id) {
    if (auto r = (*store)->put(pd::test::patterned_keyframe(id)); !r) {
      std::fprintf(stderr, "keyframe_store_writer: %s\n", r.error().c_str());
      return 1;
    }
    std::printf("stored %u\n", id);
    std::fflush(stdout);
  }
  return 0;
}
