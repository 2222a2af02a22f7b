#include "core/pipeline/pipeline.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include <Eigen/Geometry>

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
                     [&](const StageLatency& l) { return l.stage == stage && !l.carried; });
}

void ExpectSameEstimates(const PipelineSnapshot& a, const PipelineSnapshot& b, const std::string& what) {
  ASSERT_EQ(a.estimates.size(), b.estimates.size()) << what;
  for (std::size_t i = 0; i < a.estimates.size(); ++i) {
    EXPECT_EQ(a.estimates[i].source, b.estimates[i].source) << what;
    EXPECT_EQ(a.estimates[i].valid, b.estimates[i].valid) << what;
    EXPECT_EQ(a.estimates[i].h_m, b.estimates[i].h_m) << what << " " << HeightSourceName(a.estimates[i].source);
    EXPECT_EQ(a.estimates[i].sigma_m, b.estimates[i].sigma_m) << what;
  }
  ASSERT_EQ(a.p_SL.has_value(), b.p_SL.has_value()) << what;
  if (a.p_SL) {
    EXPECT_EQ(*a.p_SL, *b.p_SL) << what;
  }
  EXPECT_EQ(a.track_left.result.landmark.centroid_px, b.track_left.result.landmark.centroid_px) << what;
  EXPECT_EQ(a.track_right.result.landmark.centroid_px, b.track_right.result.landmark.centroid_px) << what;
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
  PipelineState state;
  for (int k = 0; k < 6; ++k) {
    const FramePair pair = *source.Next();
    const PipelineSnapshot s = pipeline.Step(pair, &state);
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
    // The POC surface is of the estimator's own window.
    ASSERT_TRUE(s.stereo);
    EXPECT_EQ(s.poc_surface.cols, s.stereo->window_px);
    EXPECT_EQ(s.poc_surface.rows, s.stereo->window_px);
    // The attitude is the simulated AHRS's, within a degree of the truth, not the truth itself.
    ASSERT_TRUE(s.attitude.valid);
    const double tilt_error = Eigen::AngleAxisd(s.attitude.R_WB.transpose() * pair.truth->X_WB.rotation()).angle();
    EXPECT_LT(tilt_error, 3.14159265358979 / 180.0) << "frame " << k;
    EXPECT_GT(tilt_error, 0.0) << "frame " << k;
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
  PipelineState state;
  const FramePair pair = *source.Next();
  const PipelineSnapshot s = pipeline.Step(pair, &state);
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
  PipelineState state_a, state_b;
  for (int k = 0; k < 3; ++k) {
    const PipelineSnapshot sa = pa.Step(*a.Next(), &state_a), sb = pb.Step(*b.Next(), &state_b);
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
  PipelineState state;
  for (int k = 0; k < 3; ++k) {
    const FramePair pair = *source.Next();
    const PipelineSnapshot s = pipeline.Step(pair, &state);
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
  PipelineState state;
  EXPECT_TRUE(Pipeline(c, o).Step(*source.Next(), &state).track_left.result.found);
  Config green = c;
  green.hsv = HsvThresholds{50, 70, 120, 255, 70, 255};  // nothing green on the floor
  EXPECT_FALSE(Pipeline::StateCarriesOver(c, green));  // the trackers' memory is of red
  EXPECT_TRUE(Pipeline::StateCarriesOver(c, c));
  state = PipelineState{};
  const PipelineSnapshot s = Pipeline(green, o).Step(*source.Next(), &state);
  EXPECT_FALSE(s.track_left.result.found);
  EXPECT_EQ(s.thresholds.h_lo, 50);
  const HeightEstimate* stereo = Find(s, HeightSource::kStereo);
  ASSERT_TRUE(stereo);
  EXPECT_FALSE(stereo->valid);
  EXPECT_FALSE(stereo->reason.empty());
  for (const HeightEstimate& e : s.estimates) EXPECT_TRUE(std::isfinite(e.h_m) && std::isfinite(e.sigma_m));
}

// What a real rig would have delivered: the same pairs without their truth give bit-identical
// estimates, tracks and landmark positions, on both rigs.
TEST(Pipeline, StrippingTheTruthChangesNoEstimate) {
  for (RigKind rig : {RigKind::kStereo, RigKind::kVergence}) {
    Config c;
    c.simulation.camera_rate_hz = 5.0;
    c.simulation.scenario = "figure17";
    SimulatedFrameSource source(c, rig);
    std::vector<FramePair> recorded;
    for (int k = 0; k < 8; ++k) recorded.push_back(*source.Next());
    PipelineOptions o;
    o.dense_every_n_frames = 2;
    Pipeline with(c, o), without(c, o);
    PipelineState state_with, state_without;
    for (const FramePair& pair : recorded) {
      ASSERT_TRUE(pair.truth);
      const PipelineSnapshot a = with.Step(pair, &state_with);
      const PipelineSnapshot b = without.Step(WithoutTruth(pair), &state_without);
      EXPECT_FALSE(b.truth);
      ExpectSameEstimates(a, b, std::string(RigName(rig)) + " frame " + std::to_string(a.frame_index));
      for (const HeightEstimate& e : a.estimates) EXPECT_TRUE(e.valid) << HeightSourceName(e.source) << ": " << e.reason;
    }
  }
}

// The state is the whole memory of the pipeline: a copy taken mid-flight and stepped over the
// same pairs gives the same estimates as the original (what replay's checkpoints rely on).
TEST(Pipeline, ACopiedStateResumesExactly) {
  Config c;
  c.simulation.camera_rate_hz = 5.0;
  SimulatedFrameSource source(c, RigKind::kStereo);
  std::vector<FramePair> pairs;
  for (int k = 0; k < 8; ++k) pairs.push_back(*source.Next());
  PipelineOptions o;
  o.dense_every_n_frames = 3;
  Pipeline pipeline(c, o);
  PipelineState state;
  for (int k = 0; k < 4; ++k) pipeline.Step(pairs[static_cast<std::size_t>(k)], &state);
  PipelineState checkpoint = state;
  std::vector<PipelineSnapshot> straight;
  for (int k = 4; k < 8; ++k) straight.push_back(pipeline.Step(pairs[static_cast<std::size_t>(k)], &state));
  Pipeline other(c, o);
  for (int k = 4; k < 8; ++k) {
    const PipelineSnapshot s = other.Step(pairs[static_cast<std::size_t>(k)], &checkpoint);
    ExpectSameEstimates(straight[static_cast<std::size_t>(k - 4)], s, "frame " + std::to_string(k));
    EXPECT_EQ(s.frame_index, k);
    EXPECT_EQ(s.disparity_frame_index, straight[static_cast<std::size_t>(k - 4)].disparity_frame_index);
  }
  // And a fresh state does not: the fusion filter and the trackers remember.
  PipelineState fresh;
  const PipelineSnapshot cold = other.Step(pairs[4], &fresh);
  EXPECT_NE(cold.estimates.back().sigma_m, straight[0].estimates.back().sigma_m);
}

// A bare camera pair has no attitude: the estimators assume level and say so; with the craft
// level that is right.
TEST(Pipeline, APairWithoutAttitudeIsEstimatedLevelWithAWarning) {
  Config c;
  c.simulation.camera_rate_hz = 5.0;
  SimulatedFrameSource source(c, RigKind::kStereo);
  FramePair pair = *source.Next();
  pair.attitude = AttitudeSample{};
  Pipeline pipeline(c, {});
  PipelineState state;
  const PipelineSnapshot s = pipeline.Step(pair, &state);
  EXPECT_TRUE(std::any_of(s.warnings.begin(), s.warnings.end(),
                          [](const std::string& w) { return w.find("level") != std::string::npos; }));
  const HeightEstimate* stereo = Find(s, HeightSource::kStereo);
  ASSERT_TRUE(stereo && stereo->valid);
  // The script tilts the craft by up to about a degree: 1.5 m * (1 - cos 1 deg) is 0.2 mm, plus
  // the landmark's offset from the axis; a centimetre bounds both.
  EXPECT_NEAR(stereo->h_m, pair.truth->height_m, 0.01);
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
