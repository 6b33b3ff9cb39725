#pragma once
// Every frame allocates and frees megabyte buffers (images, SSIM's float planes, serialized
// messages). glibc serves those with mmap/munmap by default, so each costs page faults on
// first touch: a third of pd-sim's run, a fifth of pd-console's, went there. Keeping them
// on the heap, where freed blocks are reused, removes that. Call once, at start.
#include <malloc.h>

namespace pd::console {

inline void reuse_large_buffers() {
  mallopt(M_MMAP_THRESHOLD, 256 << 20);
  mallopt(M_TRIM_THRESHOLD, 512 << 20);
}

}  // namespace pd::console
