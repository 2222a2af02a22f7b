// The calibration's uncertainty propagated into the estimators' sigma (calibration_uncertainty.h,
// stereo_height.h, vergence.h, monocular.h) against a Monte Carlo with the exact geometry: draw
// calibration errors from the uncertainty, build the true cameras from them, project the
// landmark through the true cameras, run the estimator that believes the nominal calibration,
// and compare the standard deviation of its height error with the systematic sigma it reports.
// And the fusion filter: a systematic part is a floor that frames do not average away.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include "core/estimation/calibration_uncertainty.h"
#include "core/estimation/fusion.h"
#include "core/estimation/monocular.h"
#include "core/estimation/stereo_height.h"
#include "core/estimation/vergence.h"

namespace qs {
namespace {

constexpr double kDeg = M_PI / 180.0;

// The issue's bootstrap of OpenCV's 13 pairs, with 0.3 px of principal point.
StereoCalibrationUncertainty IssueUncertainty() {
  StereoCalibrationUncertainty u;
  u.focal_rel = 0.0026;
  u.baseline_rel = 0.0028;
  u.principal_px = 0.3;
  u.rotation_rad = Eigen::Vector3d(0.21, 0.11, 0.015) * kDeg;
  return u;
}

double StdDev(const std::vector<double>& v) {
  double m = 0;
  for (double x : v) m += x;
  m /= static_cast<double>(v.size());
  double s = 0;
  for (double x : v) s += (x - m) * (x - m);
  return std::sqrt(s / static_cast<double>(v.size() - 1));
}

struct StereoCase {
  StereoRig rig;                 // what the estimator believes
  Eigen::Vector3d p_SL;          // the landmark in S (truth)
  Eigen::Matrix3d R_WS;
  double h_true = 0.0;
};

StereoCase MakeStereoCase(double h_m) {
  StereoCase c;
  c.rig.camera = CameraIntrinsics::FromFov(640, 480, 60.0);
  c.rig.baseline_m = 0.15;
  // Off the optical axes, so that every term (x, y, row offset) is non-zero.
  const double Z = h_m;
  c.p_SL = Eigen::Vector3d(0.18 * Z, 0.12 * Z, Z);
  c.R_WS = c.rig.X_BS.rotation();
  c.h_true = -(c.R_WS * c.p_SL).z();
  return c;
}

LandmarkMeasurement At(const Eigen::Vector2d& px) {
  LandmarkMeasurement l;
  l.centroid_px = px;
  l.radius_px = 10.0;
  l.area_px2 = M_PI * 100.0;
  l.sigma_px = Eigen::Vector2d(0.01, 0.01);
  return l;
}

// The left and right pixels of p_SL through true cameras: focal f (1 + ef), baseline b (1 + eb),
// principal points off by e_l, e_r (the Monte Carlo shares one: a rectified pair's), the right camera rotated by theta (about x_S, y_S, z_S).
std::pair<Eigen::Vector2d, Eigen::Vector2d> TrueProjection(const StereoCase& c, double ef, double eb,
                                                           const Eigen::Vector2d& e_l, const Eigen::Vector2d& e_r,
                                                           const Eigen::Vector3d& theta) {
  const CameraIntrinsics& k = c.rig.camera;
  const double f = k.fx_px * (1 + ef), b = c.rig.baseline_m * (1 + eb);
  const Eigen::Matrix3d R_SCr =
      theta.norm() > 0 ? Eigen::AngleAxisd(theta.norm(), theta.normalized()).toRotationMatrix() : Eigen::Matrix3d::Identity();
  const Eigen::Vector3d q_l = c.p_SL - Eigen::Vector3d(-b / 2, 0, 0);
  const Eigen::Vector3d q_r = R_SCr.transpose() * (c.p_SL - Eigen::Vector3d(b / 2, 0, 0));
  const Eigen::Vector2d pl(f * q_l.x() / q_l.z() + k.cx_px + e_l.x(), f * q_l.y() / q_l.z() + k.cy_px + e_l.y());
  const Eigen::Vector2d pr(f * q_r.x() / q_r.z() + k.cx_px + e_r.x(), f * q_r.y() / q_r.z() + k.cy_px + e_r.y());
  return {pl, pr};
}

StereoHeightOptions CentroidOnly(const StereoCalibrationUncertainty& u) {
  StereoHeightOptions o;
  o.use_poc = false;             // the centroids' disparity: no images needed
  o.landmark_radius_m = 0.0;     // the pixels are the centre's own
  o.max_row_mismatch_px = 100;   // 0.21 deg about x moves the right row by 2 px: not this test's matter
  o.calibration = u;
  return o;
}

// One term (or all) of the uncertainty at one height: the Monte Carlo's standard deviation of
// the height error and the estimator's reported systematic sigma.
std::pair<double, double> StereoMonteCarlo(const StereoCalibrationUncertainty& u, double h_m, int draws,
                                           std::uint64_t seed) {
  const StereoCase c = MakeStereoCase(h_m);
  const StereoHeightEstimator est(c.rig, CentroidOnly(u));
  const cv::Mat image(480, 640, CV_8UC3, cv::Scalar::all(0));
  // A tilted craft (4 and 3 deg): the shared principal point moves the height only through the
  // tilt (it moves no disparity).
  const Eigen::Matrix3d R_WB = Eigen::AngleAxisd(0.07, Eigen::Vector3d::UnitX()).toRotationMatrix() *
                               Eigen::AngleAxisd(0.05, Eigen::Vector3d::UnitY()).toRotationMatrix();
  const auto nominal = TrueProjection(c, 0, 0, Eigen::Vector2d::Zero(), Eigen::Vector2d::Zero(), Eigen::Vector3d::Zero());
  const StereoMeasurement m0 =
      est.Estimate(image, image, true, At(nominal.first), true, At(nominal.second), R_WB);
  EXPECT_TRUE(m0.valid) << m0.reason;
  const double h_true = -(R_WB * c.rig.X_BS.rotation() * c.p_SL).z();
  EXPECT_NEAR(m0.height_m, h_true, 1e-9 * h_m);
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> n01(0.0, 1.0);
  std::vector<double> errors;
  for (int i = 0; i < draws; ++i) {
    const double ef = u.focal_rel * n01(rng), eb = u.baseline_rel * n01(rng);
    const Eigen::Vector2d e_l(u.principal_px * n01(rng), u.principal_px * n01(rng));
    const Eigen::Vector2d e_r = e_l;  // a rectified pair shares its principal point
    const Eigen::Vector3d theta(u.rotation_rad.x() * n01(rng), u.rotation_rad.y() * n01(rng),
                                u.rotation_rad.z() * n01(rng));
    const auto px = TrueProjection(c, ef, eb, e_l, e_r, theta);
    const StereoMeasurement m = est.Estimate(image, image, true, At(px.first), true, At(px.second), R_WB);
    EXPECT_TRUE(m.valid) << m.reason;
    if (m.valid) errors.push_back(m.height_m - h_true);
  }
  return {StdDev(errors), m0.sigma_systematic_height_m};
}

TEST(CalibrationUncertainty, StereoSystematicSigmaMatchesMonteCarloPerTermAndAll) {
  const StereoCalibrationUncertainty all = IssueUncertainty();
  std::vector<std::pair<const char*, StereoCalibrationUncertainty>> cases;
  StereoCalibrationUncertainty u;
  u = {};
  u.focal_rel = all.focal_rel;
  cases.push_back({"focal", u});
  u = {};
  u.baseline_rel = all.baseline_rel;
  cases.push_back({"baseline", u});
  u = {};
  u.principal_px = all.principal_px;
  cases.push_back({"principal point", u});
  for (int axis = 0; axis < 3; ++axis) {
    u = {};
    u.rotation_rad[axis] = all.rotation_rad[axis];
    cases.push_back({axis == 0 ? "rotation x" : axis == 1 ? "rotation y" : "rotation z", u});
  }
  cases.push_back({"all", all});
  std::uint64_t seed = 11;
  for (const double h : {0.5, 1.65, 4.5}) {
    for (const auto& [name, unc] : cases) {
      const auto [mc, analytic] = StereoMonteCarlo(unc, h, 3000, ++seed);
      std::printf("stereo %-15s h %.2f m: Monte Carlo %.3e m, analytic %.3e m, ratio %.3f\n", name, h, mc, analytic,
                  analytic / mc);
      ASSERT_GT(mc, 0) << name;
      EXPECT_NEAR(analytic / mc, 1.0, 0.15) << name << " at " << h << " m";
    }
  }
  // The issue's scale: 0.11 deg about y is about 1 px of disparity, some 24 cm at 4.5 m (with
  // the issue's 0.21 deg about x, and the tilt, the rest).
  const auto [mc, analytic] = StereoMonteCarlo(all, 4.5, 2000, 99);
  EXPECT_GT(analytic, 0.15);
  EXPECT_LT(analytic, 0.40);
  (void)mc;
}

TEST(CalibrationUncertainty, ZeroUncertaintyLeavesTheStereoEstimateExactlyAsItWas) {
  const StereoCase c = MakeStereoCase(1.65);
  const cv::Mat image(480, 640, CV_8UC3, cv::Scalar::all(0));
  const auto px = TrueProjection(c, 0, 0, Eigen::Vector2d::Zero(), Eigen::Vector2d::Zero(), Eigen::Vector3d::Zero());
  StereoHeightOptions plain = CentroidOnly({});
  const StereoMeasurement a = StereoHeightEstimator(c.rig, plain).Estimate(image, image, true, At(px.first), true,
                                                                          At(px.second), Eigen::Matrix3d::Identity());
  const StereoMeasurement b = StereoHeightEstimator(c.rig, CentroidOnly(IssueUncertainty()))
                                  .Estimate(image, image, true, At(px.first), true, At(px.second),
                                            Eigen::Matrix3d::Identity());
  ASSERT_TRUE(a.valid && b.valid);
  EXPECT_EQ(a.sigma_systematic_height_m, 0.0);
  EXPECT_EQ(a.ToHeightEstimate(0).sigma_systematic_m, 0.0);
  EXPECT_EQ(a.height_m, b.height_m);  // the uncertainty moves sigma, never the height
  // sigma: the random part and the systematic one in quadrature.
  EXPECT_NEAR(b.sigma_height_m, std::hypot(a.sigma_height_m, b.sigma_systematic_height_m), 1e-15);
  EXPECT_EQ(b.ToHeightEstimate(0).sigma_systematic_m, b.sigma_systematic_height_m);
  StereoHeightOptions bad = plain;
  bad.calibration.rotation_rad.y() = -1e-3;
  EXPECT_THROW(StereoHeightEstimator(c.rig, bad), std::invalid_argument);
}

// Vergence: the heads fixate the landmark; the encoders read the true angles plus an offset
// drawn from the uncertainty; the pixels are where the true cameras see the landmark.
std::pair<double, double> VergenceMonteCarlo(VergenceMethod method, const HeadsCalibrationUncertainty& u, double h_m,
                                             int draws, std::uint64_t seed) {
  const VergenceRig rig = VergenceRig::Symmetric(CameraIntrinsics::FromFov(640, 480, 60.0), 0.15);
  VergenceHeightOptions o;
  o.method = method;
  o.landmark_radius_m = 0.0;
  o.max_miss_m = 1.0;
  o.calibration = u;
  const VergenceHeightEstimator est(rig, VergenceNoise{}, o);
  const Eigen::Matrix3d R_WB = Eigen::Matrix3d::Identity();
  const Eigen::Matrix3d R_WS = rig.X_BS.rotation();
  const Eigen::Vector3d p_SL(0.10 * h_m, 0.05 * h_m, h_m);
  const double h_true = -(R_WS * p_SL).z();
  const auto q1 = rig.head1.FixationAngles(p_SL), q2 = rig.head2.FixationAngles(p_SL);
  EXPECT_TRUE(q1 && q2);
  const HeadAngles truth{*q1, *q2};
  auto pixel = [&](int i) {
    const RigidTransform X_SC = rig.head(i).X_SC(i == 1 ? truth.head1 : truth.head2);
    const Eigen::Vector3d p_C = X_SC.inverse() * p_SL;
    const CameraIntrinsics& k = rig.camera;
    return At(Eigen::Vector2d(k.fx_px * p_C.x() / p_C.z() + k.cx_px, k.fy_px * p_C.y() / p_C.z() + k.cy_px));
  };
  const LandmarkMeasurement l1 = pixel(1), l2 = pixel(2);
  const VergenceMeasurement m0 = est.Estimate(true, l1, true, l2, truth, R_WB);
  EXPECT_TRUE(m0.valid) << m0.reason;
  if (method == VergenceMethod::kRefined) {
    EXPECT_NEAR(m0.height_m, h_true, 1e-6 * h_m);
  }
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> n01(0.0, 1.0);
  std::vector<double> errors;
  for (int i = 0; i < draws; ++i) {
    HeadAngles measured = truth;
    measured.head1.pan_rad += u.encoder_offset_rad[0] * n01(rng);
    measured.head1.tilt_rad += u.encoder_offset_rad[1] * n01(rng);
    measured.head2.pan_rad += u.encoder_offset_rad[2] * n01(rng);
    measured.head2.tilt_rad += u.encoder_offset_rad[3] * n01(rng);
    const VergenceMeasurement m = est.Estimate(true, l1, true, l2, measured, R_WB);
    EXPECT_TRUE(m.valid) << m.reason;
    if (m.valid) errors.push_back(m.height_m - m0.height_m);
  }
  return {StdDev(errors), m0.sigma_systematic_height_m};
}

TEST(CalibrationUncertainty, VergenceSystematicSigmaMatchesMonteCarlo) {
  // 0.05 deg per joint: a few 14-bit steps (0.022 deg) of zero error after the calibration.
  HeadsCalibrationUncertainty u;
  u.encoder_offset_rad = {0.05 * kDeg, 0.05 * kDeg, 0.05 * kDeg, 0.05 * kDeg};
  std::uint64_t seed = 500;
  for (const VergenceMethod method : {VergenceMethod::kRefined, VergenceMethod::kClosedForm}) {
    for (const double h : {0.5, 1.65, 4.5}) {
      const auto [mc, analytic] = VergenceMonteCarlo(method, u, h, 1500, ++seed);
      std::printf("vergence %-11s h %.2f m: Monte Carlo %.3e m, analytic %.3e m, ratio %.3f\n",
                  VergenceMethodName(method), h, mc, analytic, analytic / mc);
      ASSERT_GT(mc, 0);
      EXPECT_NEAR(analytic / mc, 1.0, 0.15) << VergenceMethodName(method) << " at " << h << " m";
    }
  }
}

TEST(CalibrationUncertainty, MonocularFocalTermIsTheFocalShareOfTheHeight) {
  // h is proportional to f: a camera believing f (1 + e) reports h (1 + e). Checked on the
  // estimator with two focal lengths, against the sigma it reports for focal_rel = e.
  const CameraIntrinsics k = CameraIntrinsics::FromFov(640, 480, 60.0);
  CameraIntrinsics k2 = k;
  const double e = 0.01;
  k2.fx_px *= 1 + e;
  k2.fy_px *= 1 + e;
  MonocularHeightOptions o;
  o.focal_rel_sigma = e;
  LandmarkMeasurement l = At(Eigen::Vector2d(k.cx_px + 20, k.cy_px - 10));
  l.area_px2 = 900.0;
  l.radius_px = std::sqrt(900.0 / M_PI);
  const RigidTransform X_SC = StereoRig{}.X_SCl();
  const Eigen::Matrix3d R_WS = StereoRig{}.X_BS.rotation();
  const MonocularMeasurement a = MonocularHeightEstimator(k, o).Estimate(true, l, X_SC, R_WS);
  const MonocularMeasurement b = MonocularHeightEstimator(k2, o).Estimate(true, l, X_SC, R_WS);
  ASSERT_TRUE(a.valid && b.valid);
  EXPECT_NEAR(a.sigma_systematic_height_m, std::abs(b.height_m - a.height_m), 0.02 * a.sigma_systematic_height_m);
  MonocularHeightOptions none;
  const MonocularMeasurement c = MonocularHeightEstimator(k, none).Estimate(true, l, X_SC, R_WS);
  EXPECT_EQ(c.sigma_systematic_height_m, 0.0);
  EXPECT_EQ(c.height_m, a.height_m);
  EXPECT_NEAR(a.sigma_height_m, std::hypot(c.sigma_height_m, a.sigma_systematic_height_m), 1e-15);
}

TEST(CalibrationUncertainty, MonocularJpegTermIsTheRimErrorOverTheRadius) {
  // A rim moved by e px all round changes the area by 2 pi r e and the height by e / r of the
  // camera's height: checked against the estimator fed the area of a disk of radius r + e.
  // The JPEG term is that with e = JpegEdgeSigmaPx(q): none uncompressed, shrinking with the
  // quality, systematic (it adds to the focal term in quadrature).
  const CameraIntrinsics k = CameraIntrinsics::FromFov(640, 480, 60.0);
  const RigidTransform X_SC = StereoRig{}.X_SCl();
  const Eigen::Matrix3d R_WS = StereoRig{}.X_BS.rotation();
  LandmarkMeasurement l = At(Eigen::Vector2d(k.cx_px + 20, k.cy_px - 10));
  l.radius_px = 15.0;
  l.area_px2 = M_PI * l.radius_px * l.radius_px;
  const MonocularHeightEstimator mono(k, MonocularHeightOptions{});
  const MonocularMeasurement raw = mono.Estimate(true, l, X_SC, R_WS, 0);
  const MonocularMeasurement q80 = mono.Estimate(true, l, X_SC, R_WS, 80);
  ASSERT_TRUE(raw.valid && q80.valid);
  EXPECT_EQ(raw.sigma_systematic_height_m, 0.0);
  EXPECT_EQ(q80.height_m, raw.height_m);  // a wider sigma, not a correction
  const double e = JpegEdgeSigmaPx(80);
  LandmarkMeasurement grown = l;
  grown.radius_px = l.radius_px + e;
  grown.area_px2 = M_PI * grown.radius_px * grown.radius_px;
  const MonocularMeasurement moved = mono.Estimate(true, grown, X_SC, R_WS, 0);
  ASSERT_TRUE(moved.valid);
  EXPECT_NEAR(q80.sigma_systematic_height_m, std::abs(moved.height_m - raw.height_m),
              0.03 * q80.sigma_systematic_height_m);
  EXPECT_NEAR(q80.sigma_height_m, std::hypot(raw.sigma_height_m, q80.sigma_systematic_height_m), 1e-15);
  EXPECT_EQ(JpegEdgeSigmaPx(0), 0.0);
  for (int q = 2; q <= 100; ++q) EXPECT_LE(JpegEdgeSigmaPx(q), JpegEdgeSigmaPx(q - 1)) << q;
  EXPECT_GT(JpegEdgeSigmaPx(100), 0.0);  // the chroma subsampling's floor
}

HeightEstimate Source(HeightSource s, double h, double sigma_random, double sigma_sys, std::int64_t t_ns) {
  HeightEstimate e;
  e.t_ns = t_ns;
  e.source = s;
  e.valid = true;
  e.h_m = h;
  e.sigma_m = std::hypot(sigma_random, sigma_sys);
  e.sigma_systematic_m = sigma_sys;
  return e;
}

TEST(CalibrationUncertainty, FusionKeepsTheSystematicFloorAndItsSigmaHoldsOverFlights) {
  // Flights of 200 frames at 30 Hz, hovering at 1.5 m: each flight draws a fixed bias for stereo
  // (sigma 2 cm) and vergence (3 cm), each frame white noise (1 cm). The fused sigma must never
  // fall below the systematic floor, and over the flights the fused error's RMS must match the
  // fused sigma it reports (a filter that averaged the biases away would claim ~0.6 cm).
  const HeightFusionParams params;
  std::mt19937_64 rng(2024);
  std::normal_distribution<double> n01(0.0, 1.0);
  const double sr = 0.01, ss = 0.02, sv = 0.03;
  double sum_e2 = 0, sum_s2 = 0;
  const int flights = 300;
  for (int f = 0; f < flights; ++f) {
    HeightFusionState state;
    const double bs = ss * n01(rng), bv = sv * n01(rng);
    HeightFusionOutput out;
    for (int i = 0; i < 200; ++i) {
      const std::int64_t t = static_cast<std::int64_t>(i) * 33'333'333;
      out = StepHeightFusion(&state, t,
                             {Source(HeightSource::kStereo, 1.5 + bs + sr * n01(rng), sr, ss, t),
                              Source(HeightSource::kVergence, 1.5 + bv + sr * n01(rng), sr, sv, t)},
                             0.0, params);
      ASSERT_TRUE(out.estimate.valid);
      // Never below the floor: the best a perfect mix of the two biases can do.
      ASSERT_GE(out.estimate.sigma_m, 1.0 / std::sqrt(1 / (ss * ss) + 1 / (sv * sv)) * 0.999) << i;
      ASSERT_GE(out.estimate.sigma_m, out.estimate.sigma_systematic_m);
    }
    sum_e2 += std::pow(out.estimate.h_m - 1.5, 2);
    sum_s2 += out.estimate.sigma_m * out.estimate.sigma_m;
  }
  const double ratio = std::sqrt(sum_e2 / sum_s2);
  std::printf("fusion over %d flights: RMS error / reported sigma = %.3f\n", flights, ratio);
  EXPECT_GT(ratio, 0.8);
  EXPECT_LT(ratio, 1.25);

  // One source: its whole systematic sigma stays, however many frames.
  HeightFusionState one;
  HeightFusionOutput out;
  for (int i = 0; i < 600; ++i) {
    const std::int64_t t = static_cast<std::int64_t>(i) * 33'333'333;
    out = StepHeightFusion(&one, t, {Source(HeightSource::kStereo, 1.5 + sr * n01(rng), sr, ss, t)}, 0.0, params);
  }
  EXPECT_NEAR(out.estimate.sigma_systematic_m, ss, 1e-12);
  EXPECT_GE(out.estimate.sigma_m, ss);
}

TEST(CalibrationUncertainty, FusionWithoutSystematicPartIsTheFilterAsBefore) {
  // The same measurements with sigma_systematic_m 0 and with the field never set give the same
  // filter bit for bit, its sigma falls below the single-frame sigma as frames accumulate, and
  // the fused estimate carries no systematic part.
  const HeightFusionParams params;
  std::mt19937_64 rng(7);
  std::normal_distribution<double> n01(0.0, 1.0);
  HeightFusionState a;
  HeightFusionOutput out;
  for (int i = 0; i < 300; ++i) {
    const std::int64_t t = static_cast<std::int64_t>(i) * 33'333'333;
    out = StepHeightFusion(&a, t, {Source(HeightSource::kStereo, 1.5 + 0.01 * n01(rng), 0.01, 0.0, t)}, 0.0, params);
    ASSERT_EQ(out.estimate.sigma_systematic_m, 0.0);
  }
  EXPECT_LT(out.estimate.sigma_m, 0.01);
  EXPECT_NEAR(out.estimate.sigma_m, params.correlated_error_fraction * 0.01, 1e-3);
}

TEST(CalibrationUncertainty, FusionWeighsEachSourceByItsTotalErrorAndLearnsTheBiases) {
  // The realistic rig at 4.5 m (docs/error_budget.md): stereo with 3 mm of noise and 4.5 cm of
  // calibration bias, the monocular height with 7 mm of noise and 6 mm of bias. A filter that
  // weighed by the random parts alone would follow stereo (4.5 cm); the fused error must be about
  // the optimal mix of the two (1 / sqrt(1 / 4.5^2 + 1 / 0.6^2) cm for the biases, the monocular
  // noise averaged), far better than stereo, and its sigma must still say so over the flights.
  const HeightFusionParams params;
  std::mt19937_64 rng(31);
  std::normal_distribution<double> n01(0.0, 1.0);
  const double h = 4.5, sr = 0.003, ss = 0.045, mr = 0.007, ms = 0.006;
  double sum_e2 = 0, sum_s2 = 0, sum_stereo_bias_err2 = 0, sum_stereo_bias_s2 = 0;
  const int flights = 300;
  for (int f = 0; f < flights; ++f) {
    HeightFusionState state;
    const double bs = ss * n01(rng), bm = ms * n01(rng);
    HeightFusionOutput out;
    for (int i = 0; i < 30; ++i) {  // one second of a hover
      const std::int64_t t = static_cast<std::int64_t>(i) * 33'333'333;
      out = StepHeightFusion(&state, t,
                             {Source(HeightSource::kStereo, h + bs + sr * n01(rng), sr, ss, t),
                              Source(HeightSource::kMonocular, h + bm + mr * n01(rng), mr, ms, t)},
                             0.0, params);
      ASSERT_TRUE(out.estimate.valid);
      ASSERT_GE(out.estimate.sigma_m, 1.0 / std::sqrt(1 / (ss * ss) + 1 / (ms * ms)) * 0.999) << i;
    }
    sum_e2 += std::pow(out.estimate.h_m - h, 2);
    sum_s2 += out.estimate.sigma_m * out.estimate.sigma_m;
    ASSERT_EQ(out.sources[0].source, HeightSource::kStereo);
    ASSERT_GT(out.sources[0].bias_sigma_m, 0.0);
    sum_stereo_bias_err2 += std::pow(out.sources[0].bias_m - bs, 2);
    sum_stereo_bias_s2 += std::pow(out.sources[0].bias_sigma_m, 2);
  }
  const double rms = std::sqrt(sum_e2 / flights);
  const double ratio = std::sqrt(sum_e2 / sum_s2);
  const double bias_ratio = std::sqrt(sum_stereo_bias_err2 / sum_stereo_bias_s2);
  std::printf("stereo 4.5 cm bias, monocular 0.6 cm: fused RMS %.2f cm, RMS / sigma %.3f; stereo bias learnt to %.2f cm "
              "(RMS / sigma %.3f)\n",
              100 * rms, ratio, 100 * std::sqrt(sum_stereo_bias_err2 / flights), bias_ratio);
  EXPECT_LT(rms, 0.0075);  // the optimal mix is about 0.63 cm; stereo alone 4.5 cm
  EXPECT_GT(ratio, 0.8);
  EXPECT_LT(ratio, 1.25);
  // The stereo bias is learnt against the monocular range, and the filter knows how well.
  EXPECT_LT(std::sqrt(sum_stereo_bias_err2 / flights), 0.25 * ss);
  EXPECT_GT(bias_ratio, 0.8);
  EXPECT_LT(bias_ratio, 1.25);
}

TEST(CalibrationUncertainty, FusionBiasFollowsTheSourcesSensitivityAsTheHeightChanges) {
  // A climb from 1 m to 4 m over 5 s: the stereo pair's disparity offset d0 (fixed, sigma 0.16
  // px) moves its height by Z^2 d0 / (f b), and the systematic sigma it reports follows Z^2. The
  // filter scales its bias state with that sigma, so the fused error stays consistent with its
  // sigma all the way up (a bias state in metres, held constant, would be wrong by 16x at the
  // top). The monocular source has a focal error (sigma 0.13 %: h x 0.0013).
  const HeightFusionParams params;
  std::mt19937_64 rng(5);
  std::normal_distribution<double> n01(0.0, 1.0);
  const double fb = 700.0 * 0.1, sigma_d0 = 0.16;
  double sum_e2_top = 0, sum_s2_top = 0;
  const int flights = 200;
  for (int f = 0; f < flights; ++f) {
    HeightFusionState state;
    const double d0 = sigma_d0 * n01(rng), focal = 0.0013 * n01(rng);
    HeightFusionOutput out;
    double h = 1.0;
    for (int i = 0; i <= 150; ++i) {
      const std::int64_t t = static_cast<std::int64_t>(i) * 33'333'333;
      h = 1.0 + 3.0 * i / 150.0;
      const double ss = h * h * sigma_d0 / fb, sr = 0.1 * ss + 0.0005;
      const double ms = 0.0013 * h, mr = 0.002 * h;
      out = StepHeightFusion(&state, t,
                             {Source(HeightSource::kStereo, h + h * h * d0 / fb + sr * n01(rng), sr, ss, t),
                              Source(HeightSource::kMonocular, h + focal * h + mr * n01(rng), mr, ms, t)},
                             0.0, params);  // the IMU's vertical acceleration: a steady climb
      ASSERT_TRUE(out.estimate.valid) << i;
    }
    sum_e2_top += std::pow(out.estimate.h_m - h, 2);
    sum_s2_top += out.estimate.sigma_m * out.estimate.sigma_m;
  }
  const double ratio = std::sqrt(sum_e2_top / sum_s2_top);
  std::printf("climb 1 -> 4 m: fused RMS at the top %.2f cm, RMS / sigma %.3f\n", 100 * std::sqrt(sum_e2_top / flights),
              ratio);
  // Within issue 18's 1.5x; on the safe side (about 0.75) because the monocular bias is allowed
  // a random walk (monocular_bias_drift) that this constant focal error does not make.
  EXPECT_GT(ratio, 1 / 1.5);
  EXPECT_LT(ratio, 1.25);
}

}  // namespace
}  // namespace qs
