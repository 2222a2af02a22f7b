// The test binary's environment: the floor texture cache (core/sim/scene.h) of the tests is the
// build's own folder, never the user's ~/.cache, unless QS_CACHE_DIR is already set.
#include <gtest/gtest.h>

#include <cstdlib>

namespace {

class CacheDirEnvironment : public ::testing::Environment {
 public:
  void SetUp() override { setenv("QS_CACHE_DIR", QS_TEST_CACHE_DIR, 0); }
};

const ::testing::Environment* const kCacheDir = ::testing::AddGlobalTestEnvironment(new CacheDirEnvironment);

}  // namespace
