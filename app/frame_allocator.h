// Allocator policy for the programs (quadsight, quadsight-cli): keep frame-sized buffers in the
// heap. glibc serves blocks of 128 KiB or more (a 640x480 BGR image is 900 KiB) from fresh
// mmap()s until its adaptive threshold grows, and returns heap tops over 128 KiB to the system;
// a loop that allocates and frees frames then page-faults on every image it writes. Measured:
// `fly` on one core, x10.7 -> x11.4 real time. The texture generator's 70 MB scratch buffers
// stay above the threshold and go back to the system as before.
#pragma once

#if defined(__GLIBC__)
#include <malloc.h>
#endif

namespace qs::app {

inline void KeepFrameBuffersInHeap() {
#if defined(__GLIBC__)
  mallopt(M_MMAP_THRESHOLD, 32 << 20);
  mallopt(M_TRIM_THRESHOLD, 128 << 20);
#endif
}

}  // namespace qs::app
