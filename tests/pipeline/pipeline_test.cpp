#include "core/pipeline/pipeline.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "core/sim/simulated_source.h"

namespace qs {
namespace {

const HeightEstimate* Find(const PipelineSnapshot& s, HeightSource source) {
  for (const HeightEstimate& e : s.estimates) {
    if (e.source == source) return &e;
  }
  return nullptr;
}

// Whether `stage` ran on this frame (a carried latency is the last run's).
bool HasStage(const PipelineSnapshot& s, const std::string& stage) {
  return std::any_of(s.latencies.begin(), s.latencies.end(),
                     [&](const StageLatency& l) { return l.stage == stage && !l.carried && l.ms >= 0.0; });
}

TEST(Pipeline, StereoHeightIsWithinAFewCentimetresOfTheTruth) {
  Config c;
  c.simulation.scenario = "staircase";
  c.simulation.camera_rate_hz = 1.0;  // 0.5 m .. 1.75 m over the frames below
  SimulatedFrameSource source(c, RigKind::kStereo);
  PipelineOptions options;
  options.dense_every_n_frames = 3;
  options.disparity_method = DisparityMethod::kBm;
  Pipeline pipeline(c, options);
  for (int k = 0; k < 6; ++k) {
    const FramePair pair = *source.Next();
    const PipelineSnapshot s = pipeline.Process(pair);
    EXPECT_EQ(s.frame_index, k);
    // Stereo, monocular and fused, in that order.
    ASSERT_EQ(s.estimates.size(), 3u);
    EXPECT_EQ(s.estimates[0].source, HeightSource::kStereo);
    EXPECT_EQ(s.estimates[1].source, HeightSource::kMonocular);
    EXPECT_EQ(s.estimates[2].source, HeightSource::kFused);
    for (const HeightEstimate& e : s.estimates) {
      ASSERT_TRUE(e.valid) << HeightSourceName(e.source) << ": " << e.reason;
      EXPECT_NEAR(e.h_m, pair.truth->height_m, 0.03) << HeightSourceName(e.source) << ", frame " << k;
      EXPECT_GT(e.sigma_m, 0.0);
    }
    ASSERT_TRUE(s.p_SL);
    EXPECT_TRUE(s.track_left.result.found);
    EXPECT_TRUE(s.track_right.result.found);
    ASSERT_TRUE(s.landmark_disparity_px);
    EXPECT_NEAR(*s.landmark_disparity_px, pair.truth->disparity_px, 0.5);
    EXPECT_TRUE(HasStage(s, "track left"));
    EXPECT_TRUE(HasStage(s, "stereo height"));
    EXPECT_FALSE(s.poc_surface.empty());
    // The dense map is computed on frames 0 and 3 and carried in between, in full-size pixels.
    ASSERT_TRUE(s.has_disparity);
    EXPECT_EQ(s.disparity_frame_index, k / 3 * 3);
    EXPECT_EQ(HasStage(s, "dense disparity"), k % 3 == 0);
    EXPECT_EQ(s.disparity_method, DisparityMethod::kBm);
  }
}

TEST(Pipeline, DenseDisparityOfTheFloorMatchesTheTruthInFullSizePixels) {
  Config c;
  SimulatedFrameSource source(c, RigKind::kStereo);
  Pipeline pipeline(c, {});
  const FramePair pair = *source.Next();
  const PipelineSnapshot s = pipeline.Process(pair);
  ASSERT_TRUE(s.has_disparity && s.disparity.valid) << s.disparity.reason;
  // The floor is a plane at the rig's depth: the median of the valid map is f b / Z.
  std::vector<float> valid;
  for (int y = 0; y < s.disparity.disparity_px.rows; ++y) {
    for (int x = 0; x < s.disparity.disparity_px.cols; ++x) {
      const float d = s.disparity.disparity_px.at<float>(y, x);
      if (std::isfinite(d)) valid.push_back(d);
    }
  }
  ASSERT_GT(valid.size(), static_cast<std::size_t>(s.disparity.disparity_px.total() / 2));
  std::nth_element(valid.begin(), valid.begin() + static_cast<long>(valid.size() / 2), valid.end());
  EXPECT_NEAR(valid[valid.size() / 2], pair.truth->disparity_px, 1.5);
}

TEST(Pipeline, IsDeterministic) {
  Config c;
  c.simulation.camera_rate_hz = 2.0;
  SimulatedFrameSource a(c, RigKind::kStereo), b(c, RigKind::kStereo);
  PipelineOptions o;
  o.dense_disparity = false;
  Pipeline pa(c, o), pb(c, o);
  for (int k = 0; k < 3; ++k) {
    const PipelineSnapshot sa = pa.Process(*a.Next()), sb = pb.Process(*b.Next());
    ASSERT_EQ(sa.estimates.size(), sb.estimates.size());
    for (std::size_t i = 0; i < sa.estimates.size(); ++i) {
      EXPECT_EQ(sa.estimates[i].h_m, sb.estimates[i].h_m);
      EXPECT_EQ(sa.estimates[i].sigma_m, sb.estimates[i].sigma_m);
    }
    EXPECT_FALSE(sa.has_disparity);
  }
}

TEST(Pipeline, VergenceRigEstimatesFromTheHeadAngles) {
  Config c;
  c.simulation.camera_rate_hz = 2.0;
  SimulatedFrameSource source(c, RigKind::kVergence);
  Pipeline pipeline(c, {});
  for (int k = 0; k < 3; ++k) {
    const FramePair pair = *source.Next();
    const PipelineSnapshot s = pipeline.Process(pair);
    EXPECT_EQ(s.rig, RigKind::kVergence);
    EXPECT_TRUE(s.track_left.result.found);
    EXPECT_TRUE(s.track_right.result.found);
    EXPECT_FALSE(s.has_disparity);  // the heads' images are not a rectified pair
    for (HeightSource src : {HeightSource::kVergence, HeightSource::kMonocular, HeightSource::kFused}) {
      const HeightEstimate* e = Find(s, src);
      ASSERT_TRUE(e) << HeightSourceName(src);
      ASSERT_TRUE(e->valid) << HeightSourceName(src) << ": " << e->reason;
      EXPECT_NEAR(e->h_m, pair.truth->height_m, 0.03) << HeightSourceName(src);
    }
    EXPECT_EQ(Find(s, HeightSource::kStereo), nullptr);
    EXPECT_TRUE(s.vergence && s.p_SL);
  }
}

TEST(Pipeline, NewThresholdsApplyBetweenFrames) {
  Config c;
  c.simulation.camera_rate_hz = 2.0;
  SimulatedFrameSource source(c, RigKind::kStereo);
  PipelineOptions o;
  o.dense_disparity = false;
  Pipeline pipeline(c, o);
  EXPECT_TRUE(pipeline.Process(*source.Next()).track_left.result.found);
  Config green = c;
  green.hsv = HsvThresholds{50, 70, 120, 255, 70, 255};  // nothing green on the floor
  pipeline.Configure(green, o);
  const PipelineSnapshot s = pipeline.Process(*source.Next());
  EXPECT_FALSE(s.track_left.result.found);
  EXPECT_EQ(s.thresholds.h_lo, 50);
  const HeightEstimate* stereo = Find(s, HeightSource::kStereo);
  ASSERT_TRUE(stereo);
  EXPECT_FALSE(stereo->valid);
  EXPECT_FALSE(stereo->reason.empty());
  for (const HeightEstimate& e : s.estimates) EXPECT_TRUE(std::isfinite(e.h_m) && std::isfinite(e.sigma_m));
}

TEST(PipelineOptions, ValidateNamesTheField) {
  PipelineOptions o;
  o.dense_scale = 0.0;
  EXPECT_THROW(o.Validate(), std::invalid_argument);
  o = {};
  o.dense_every_n_frames = 0;
  EXPECT_THROW(Pipeline(Config{}, o), std::invalid_argument);
}

}  // namespace
}  // namespace qs
