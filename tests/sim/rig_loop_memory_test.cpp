// The soak's leak (issue 19, soak_bench): SimulatedRigs stepped its stereo branch on a thread
// started for each frame, and OpenCV kept a per-thread slot of every thread that ever ran its
// parallel code (connectedComponents in the tracker): ~0.8 kB of heap a frame, 90 MB in a
// simulated hour. Stepping in parallel must leave the heap where it was after a warm-up.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>

#if defined(__GLIBC__)
#include <malloc.h>
#endif

#include "core/config/config.h"
#include "core/pipeline/pipeline.h"
#include "core/sim/pair_simulator.h"
#include "core/sim/rig_loop.h"
#include "core/sim/scene.h"

namespace qs {
namespace {

TEST(SimulatedRigsMemory, SteppingBothRigsInParallelDoesNotGrowTheHeap) {
#if !defined(__GLIBC__)
  GTEST_SKIP() << "heap statistics need glibc's mallinfo2";
#else
  const Config config;
  const Scene scene = Scene::FromConfig(config);
  PipelineOptions po;
  po.dense_disparity = false;
  po.poc_surface = false;
  const Pipeline pipeline(config, po);
  RigLoopOptions options;
  ASSERT_TRUE(options.parallel && options.stereo && options.vergence);
  SimulatedRigs rigs(config, pipeline, scene, options);
  PipelineState state;
  const double dt = 1.0 / 30;
  auto step = [&](int i) {
    const double t = i * dt;
    // A slow hover wobble, so that the trackers work every frame.
    const RigidTransform X_WB = BodyPoseForRigHeight(pipeline.stereo_rig().X_BS, 0.02 * std::sin(t),
                                                     0.02 * std::cos(0.7 * t), 1.2, 0, 0, 0);
    AttitudeSample attitude;
    attitude.valid = true;
    attitude.R_WB = X_WB.rotation();
    const auto t_ns = static_cast<std::int64_t>(std::llround(t * 1e9));
    const RigLoopFrame f = rigs.Step(X_WB, attitude, t_ns, static_cast<std::uint64_t>(i), static_cast<std::uint64_t>(i) + 7,
                                     dt, &state);
    ASSERT_TRUE(f.stereo && f.vergence);
    ASSERT_TRUE(f.fusion.fused.valid) << "frame " << i;
  };
  auto heap_bytes = [] {
    const struct mallinfo2 m = mallinfo2();  // all arenas
    return static_cast<double>(m.uordblks + m.hblkhd);
  };
  rigs.Start(BodyPoseForRigHeight(pipeline.stereo_rig().X_BS, 0, 0.02, 1.2, 0, 0, 0));
  for (int i = 0; i < 60; ++i) step(i);  // warm-up: caches, buffers, the worker thread
  const double before = heap_bytes();
  const int frames = 250;
  for (int i = 60; i < 60 + frames; ++i) step(i);
  const double growth = heap_bytes() - before;
  // A thread per frame grew it by ~200 kB here; a steady loop by nothing but noise.
  EXPECT_LT(growth, 64e3) << growth / frames << " bytes a frame";
#endif
}

}  // namespace
}  // namespace qs
