#include "core/estimation/fusion.h"

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <random>

namespace qs {
namespace {

HeightEstimate Meas(HeightSource s, std::int64_t t_ns, double h, double sigma) {
  HeightEstimate e;
  e.t_ns = t_ns;
  e.source = s;
  e.valid = true;
  e.h_m = h;
  e.sigma_m = sigma;
  return e;
}

constexpr std::int64_t kFrameNs = 33'333'333;

// Truth: constant velocity driven by white acceleration of sigma_a (the filter's own model,
// discretised exactly as the filter does); two sources with known sigmas.
TEST(HeightFusion, NeesIsConsistentAndCovarianceStaysPositiveDefinite) {
  HeightFusionParams p;
  p.accel_sigma_m_s2 = 0.5;
  p.correlated_error_fraction = 0.0;  // the errors here are white
  std::mt19937 rng(9);
  std::normal_distribution<double> n(0, 1);
  double nees_sum = 0;
  int count = 0;
  const double dt = 1e-9 * kFrameNs;
  for (int run = 0; run < 100; ++run) {
    HeightFusionState s;
    Eigen::Vector2d x(1.5, 0.0);
    for (int k = 0; k < 200; ++k) {
      const std::int64_t t = k * kFrameNs;
      if (k > 0) {
        const double a = p.accel_sigma_m_s2 * n(rng);
        x = Eigen::Vector2d(x(0) + dt * x(1) + 0.5 * dt * dt * a, x(1) + dt * a);
      }
      const std::vector<HeightEstimate> z{Meas(HeightSource::kStereo, t, x(0) + 0.01 * n(rng), 0.01),
                                          Meas(HeightSource::kVergence, t, x(0) + 0.03 * n(rng), 0.03)};
      const HeightFusionOutput o = StepHeightFusion(&s, t, z, std::nullopt, p);
      ASSERT_TRUE(o.estimate.valid);
      const Eigen::SelfAdjointEigenSolver<HeightFusionState::Matrix> eig(s.P);
      ASSERT_GT(eig.eigenvalues().minCoeff(), 0.0) << "run " << run << " step " << k;
      if (k >= 20) {  // past the start-up, where v is still the prior
        const Eigen::Vector2d e = s.x.head<2>() - x;
        nees_sum += e.dot(s.P.topLeftCorner<2, 2>().inverse() * e);
        ++count;
      }
    }
  }
  // E[NEES] = 2 for a consistent 2-state filter.
  EXPECT_NEAR(nees_sum / count, 2.0, 0.2);
}

TEST(HeightFusion, SigmaIsFlooredAtTheCorrelatedPartOfOneFramesCombination) {
  HeightFusionState s;
  HeightFusionParams p;  // the default: errors correlated in time
  HeightFusionOutput o;
  for (int k = 0; k < 100; ++k) {
    const std::int64_t t = k * kFrameNs;
    o = StepHeightFusion(&s, t, {Meas(HeightSource::kStereo, t, 2.0, 0.01), Meas(HeightSource::kVergence, t, 2.0, 0.02)},
                         std::nullopt, p);
  }
  EXPECT_NEAR(o.estimate.sigma_m, p.correlated_error_fraction / std::sqrt(1 / 1e-4 + 1 / 4e-4), 1e-9);
  p.correlated_error_fraction = 0.0;
  HeightFusionState t;
  for (int k = 0; k < 100; ++k) {
    const std::int64_t tk = k * kFrameNs;
    o = StepHeightFusion(&t, tk, {Meas(HeightSource::kStereo, tk, 2.0, 0.01), Meas(HeightSource::kVergence, tk, 2.0, 0.02)},
                         std::nullopt, p);
  }
  EXPECT_LT(o.estimate.sigma_m, 0.8 / std::sqrt(1 / 1e-4 + 1 / 4e-4));  // below the default floor
}

TEST(HeightFusion, FusedSigmaIsBelowEverySourceAndStartsFromTheWeightedMean) {
  HeightFusionState s;
  const HeightFusionParams p;
  const HeightFusionOutput o = StepHeightFusion(
      &s, 0, {Meas(HeightSource::kStereo, 0, 2.0, 0.01), Meas(HeightSource::kVergence, 0, 2.03, 0.02)}, std::nullopt, p);
  ASSERT_TRUE(o.estimate.valid);
  EXPECT_EQ(o.estimate.source, HeightSource::kFused);
  EXPECT_NEAR(o.estimate.h_m, (2.0 / 1e-4 + 2.03 / 4e-4) / (1 / 1e-4 + 1 / 4e-4), 1e-12);
  EXPECT_LT(o.estimate.sigma_m, 0.01);
  EXPECT_TRUE(o.reset);
  EXPECT_FALSE(o.disagreement);
}

TEST(HeightFusion, LearnsTheMonocularBiasWhileStereoIsValidAndKeepsItAfter) {
  HeightFusionState s;
  const HeightFusionParams p;
  std::mt19937 rng(4);
  std::normal_distribution<double> n(0, 1);
  HeightFusionOutput o;
  int k = 0;
  for (; k < 150; ++k) {  // 5 s with both: the monocular reads 6 mm high
    const std::int64_t t = k * kFrameNs;
    o = StepHeightFusion(&s, t, {Meas(HeightSource::kStereo, t, 3.0 + 0.002 * n(rng), 0.002),
                                 Meas(HeightSource::kMonocular, t, 3.006 + 0.001 * n(rng), 0.005)},
                         std::nullopt, p);
  }
  EXPECT_NEAR(o.estimate.h_m, 3.0, 0.002);
  EXPECT_NEAR(s.x(2), 0.006, 0.002);
  for (; k < 170; ++k) {  // stereo lost: the monocular alone, its bias removed
    const std::int64_t t = k * kFrameNs;
    o = StepHeightFusion(&s, t, {Meas(HeightSource::kMonocular, t, 3.006 + 0.001 * n(rng), 0.005)}, std::nullopt, p);
  }
  ASSERT_TRUE(o.estimate.valid);
  EXPECT_NEAR(o.estimate.h_m, 3.0, 0.003);
}

TEST(HeightFusion, GatesOutliersAndFlagsDisagreement) {
  HeightFusionState s;
  const HeightFusionParams p;
  for (int k = 0; k < 30; ++k) {
    const std::int64_t t = k * kFrameNs;
    StepHeightFusion(&s, t, {Meas(HeightSource::kStereo, t, 1.5, 0.005), Meas(HeightSource::kMonocular, t, 1.5, 0.02)},
                     std::nullopt, p);
  }
  const std::int64_t t = 30 * kFrameNs;
  const HeightFusionOutput o = StepHeightFusion(
      &s, t, {Meas(HeightSource::kStereo, t, 1.5, 0.005), Meas(HeightSource::kMonocular, t, 2.5, 0.02)}, std::nullopt, p);
  ASSERT_TRUE(o.estimate.valid);
  EXPECT_NEAR(o.estimate.h_m, 1.5, 0.005);
  ASSERT_EQ(o.sources.size(), 2u);
  EXPECT_TRUE(o.sources[0].used);
  EXPECT_FALSE(o.sources[1].used);
  EXPECT_GT(o.sources[1].nis, 16.0);
  EXPECT_TRUE(o.disagreement);
  EXPECT_NE(o.warning.find("stereo and monocular disagree"), std::string::npos) << o.warning;
}

TEST(HeightFusion, RestartsAfterAPersistentJumpAndCoastsOut) {
  HeightFusionState s;
  HeightFusionParams p;
  int k = 0;
  for (; k < 20; ++k)
    StepHeightFusion(&s, k * kFrameNs, {Meas(HeightSource::kStereo, k * kFrameNs, 1.0, 0.005)}, std::nullopt, p);
  HeightFusionOutput o;
  bool restarted = false;
  for (int j = 0; j < p.reset_after_rejections; ++j, ++k) {
    o = StepHeightFusion(&s, k * kFrameNs, {Meas(HeightSource::kStereo, k * kFrameNs, 3.0, 0.005)}, std::nullopt, p);
    restarted = restarted || o.reset;
  }
  EXPECT_TRUE(restarted);
  EXPECT_NEAR(o.estimate.h_m, 3.0, 1e-9);
  // No measurements: valid while coasting, then invalid with a reason.
  const std::int64_t t0 = k * kFrameNs;
  EXPECT_TRUE(StepHeightFusion(&s, t0 + 100'000'000, {}, std::nullopt, p).estimate.valid);
  const HeightFusionOutput late = StepHeightFusion(&s, t0 + 1'000'000'000, {}, std::nullopt, p);
  EXPECT_FALSE(late.estimate.valid);
  EXPECT_FALSE(late.estimate.reason.empty());
  EXPECT_TRUE(std::isfinite(late.estimate.h_m));
  // Invalid and non-finite measurements are ignored; before any, the output is invalid.
  HeightFusionState fresh;
  HeightEstimate bad = Meas(HeightSource::kStereo, 0, std::nan(""), 0.01);
  EXPECT_FALSE(StepHeightFusion(&fresh, 0, {bad}, std::nullopt, p).estimate.valid);
  EXPECT_FALSE(fresh.initialized);
}

TEST(HeightFusion, TheAccelerationInputRemovesTheLagOfAClimb) {
  // A climb at 0.5 m/s^2 from rest, 1 s: with the acceleration as input the filter follows it
  // with a smaller error than the constant-velocity model.
  HeightFusionParams p;
  std::mt19937 rng(2);
  std::normal_distribution<double> n(0, 0.02);
  HeightFusionState cv, imu;
  double err_cv = 0, err_imu = 0;
  for (int k = 0; k < 60; ++k) {
    const double t = k * 1e-9 * kFrameNs, a = t < 1.0 ? 0.5 : 0.0;
    const double h = 1.0 + (t < 1.0 ? 0.25 * t * t : 0.25 + 0.5 * (t - 1.0));
    const std::vector<HeightEstimate> z{Meas(HeightSource::kVergence, k * kFrameNs, h + n(rng), 0.02)};
    const double e1 = StepHeightFusion(&cv, k * kFrameNs, z, std::nullopt, p).estimate.h_m - h;
    const double e2 = StepHeightFusion(&imu, k * kFrameNs, z, a, p).estimate.h_m - h;
    if (k > 10) {
      err_cv += e1 * e1;
      err_imu += e2 * e2;
    }
  }
  EXPECT_LT(err_imu, err_cv);
  HeightFusionParams bad;
  bad.gate_sigma = 0;
  EXPECT_THROW(bad.Validate(), std::invalid_argument);
}

}  // namespace
}  // namespace qs
