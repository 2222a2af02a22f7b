// QS_FUZZ_CHECK: a fuzz target's invariant. Unlike assert() it holds in every build, also in the
// Release builds where the corpus replays run (tests/fuzz/CMakeLists.txt): a failed check prints
// the condition and aborts, which libFuzzer records as a crash and ctest as a failure.
#pragma once

#include <cstdio>
#include <cstdlib>

#define QS_FUZZ_CHECK(condition)                                                      \
  do {                                                                                \
    if (!(condition)) {                                                               \
      std::fprintf(stderr, "%s:%d: fuzz check failed: %s\n", __FILE__, __LINE__, #condition); \
      std::abort();                                                                   \
    }                                                                                 \
  } while (0)
