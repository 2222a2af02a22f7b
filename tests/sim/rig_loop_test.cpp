#include "core/sim/rig_loop.h"

#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include "core/config/config.h"

namespace qs {
namespace {

// Once the trackers hold the landmark, a stereo frame is rendered only around it (the rest of
// the image stays black), and its tracks and estimate equal those of the whole frame.
// Once the trackers hold the landmark, a stereo frame is rendered only around it (the rest of
// the image stays black), and the pipeline's tracks and estimate equal those of the whole frame.
TEST(RigLoop, RendersOnlyAroundTheLandmarkAndGivesTheWholeFramesEstimate) {
  const Config config;
  const Scene scene = Scene::FromConfig(config);
  PipelineOptions po;
  po.dense_disparity = false;
  po.poc_surface = false;
  const Pipeline pipeline(config, po);
  const StereoRig& rig = pipeline.stereo_rig();
  const StereoPairSimulator sim(rig, SensorModel::FromConfig(config.sensor));
  PipelineState part_state, whole_state;
  for (int k = 0; k < 4; ++k) {
    const std::int64_t t_ns = k * 33'333'333;
    const RigidTransform X_WB = BodyPoseForRigHeight(rig.X_BS, 0.01 * k, -0.005 * k, 1.5 + 0.01 * k, 0.01, -0.01, 0.1 * k);
    AttitudeSample attitude;
    attitude.valid = true;
    attitude.R_WB = X_WB.rotation();
    std::array<cv::Rect, 2> rendered = pipeline.PredictReads(RigKind::kStereo, part_state, t_ns);
    FramePair part = sim.Render(scene, X_WB, t_ns, 100 + k, nullptr, rendered);
    part.attitude = attitude;
    const RigResult a = StepRenderedRig(pipeline, &part_state, &part, &rendered, [&](int camera, cv::Mat* image) {
      sim.RenderWhole(scene, part, 100 + k, camera, image);
    });
    FramePair whole = sim.Render(scene, X_WB, t_ns, 100 + k);
    whole.attitude = attitude;
    const RigResult b = pipeline.StepRig(whole, &whole_state);
    ASSERT_TRUE(a.stereo && b.stereo);
    ASSERT_TRUE(a.stereo->valid) << a.stereo->reason;
    EXPECT_EQ(a.stereo->height_m, b.stereo->height_m);
    EXPECT_EQ(a.stereo->sigma_height_m, b.stereo->sigma_height_m);
    EXPECT_EQ(a.track_left.result.landmark.centroid_px, b.track_left.result.landmark.centroid_px);
    EXPECT_EQ(a.track_right.result.landmark.centroid_px, b.track_right.result.landmark.centroid_px);
    EXPECT_EQ(part_state.stereo.left.last_centroid_px, whole_state.stereo.left.last_centroid_px);
    cv::Mat grey;
    cv::cvtColor(part.left, grey, cv::COLOR_BGR2GRAY);
    const double drawn = static_cast<double>(cv::countNonZero(grey)) / static_cast<double>(grey.total());
    if (k == 0) {
      EXPECT_GT(drawn, 0.99);  // no track yet: the whole frame
    } else {
      EXPECT_LT(drawn, 0.3) << "frame " << k;  // the ROI and the POC window only
      EXPECT_EQ(cv::countNonZero(grey(cv::Rect(0, 0, 64, 64))), 0);
      // Everything the stages read was rendered.
      EXPECT_TRUE(RegionHolds(rendered[0], a.read[0], part.left.size()));
      EXPECT_TRUE(RegionHolds(rendered[1], a.read[1], part.right.size()));
      EXPECT_FALSE(rendered[0].empty());
    }
  }
}

// A region that misses what a stage reads (here: a region away from the landmark, so the
// tracker searches the whole frame) is rendered whole and the rig stepped again, with the whole
// frame's result.
TEST(RigLoop, AReadOutsideTheRegionRendersTheCameraWhole) {
  const Config config;
  const Scene scene = Scene::FromConfig(config);
  PipelineOptions po;
  po.dense_disparity = false;
  const Pipeline pipeline(config, po);
  const StereoPairSimulator sim(pipeline.stereo_rig(), SensorModel::FromConfig(config.sensor));
  const RigidTransform X_WB = BodyPoseForRigHeight(pipeline.stereo_rig().X_BS, 0, 0, 1.5, 0, 0, 0);
  std::array<cv::Rect, 2> rendered{cv::Rect(0, 0, 64, 64), cv::Rect(0, 0, 64, 64)};
  FramePair part = sim.Render(scene, X_WB, 0, 5, nullptr, rendered);
  int whole_renders = 0;
  PipelineState state, whole_state;
  const RigResult a = StepRenderedRig(pipeline, &state, &part, &rendered, [&](int camera, cv::Mat* image) {
    ++whole_renders;
    sim.RenderWhole(scene, part, 5, camera, image);
  });
  EXPECT_EQ(whole_renders, 2);
  EXPECT_TRUE(rendered[0].empty() && rendered[1].empty());
  const RigResult b = pipeline.StepRig(sim.Render(scene, X_WB, 0, 5), &whole_state);
  ASSERT_TRUE(a.stereo && a.stereo->valid);
  EXPECT_EQ(a.stereo->height_m, b.stereo->height_m);
}

TEST(RigLoop, RegionHoldsOnlyWhatWasRendered) {
  const cv::Size frame(640, 480);
  EXPECT_TRUE(RegionHolds(cv::Rect(), cv::Rect(10, 10, 50, 50), frame));  // a whole frame holds anything
  EXPECT_TRUE(RegionHolds(cv::Rect(0, 0, 100, 100), cv::Rect(10, 10, 50, 50), frame));
  EXPECT_FALSE(RegionHolds(cv::Rect(0, 0, 100, 100), cv::Rect(60, 10, 50, 50), frame));
  // Only the part inside the image is read.
  EXPECT_TRUE(RegionHolds(cv::Rect(600, 440, 40, 40), cv::Rect(610, 450, 100, 100), frame));
}

}  // namespace
}  // namespace qs
