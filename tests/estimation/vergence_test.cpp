#include "core/estimation/vergence.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "core/geometry/rotation.h"
#include "core/config/config.h"
#include "core/sim/pair_simulator.h"
#include "core/sim/servo_heads.h"
#include "core/vision/tracker.h"

namespace qs {
namespace {

VergenceRig DefaultRig() { return Config().MakeVergenceRig(); }

// A landmark measurement at an exact pixel (no tracker involved).
LandmarkMeasurement At(const Eigen::Vector2d& px, double sigma_px = 0.0) {
  LandmarkMeasurement l;
  l.centroid_px = px;
  l.sigma_px = {sigma_px, sigma_px};
  l.radius_px = 10;
  l.area_px2 = M_PI * 100;
  return l;
}

Eigen::Vector2d Principal(const VergenceRig& rig) { return {rig.camera.cx_px, rig.camera.cy_px}; }

TEST(VergenceClosedForm, MatchesThePapersGeometry) {
  // Symmetric fixation at depth Z on the centre line: tan a = (D/2) / Z.
  const double D = 0.15, Z = 1.95;
  const double a = std::atan(0.5 * D / Z);
  const ClosedFormVergence c = VergenceClosedForm(a, a, 0.0, D);
  ASSERT_TRUE(c.valid) << c.reason;
  EXPECT_NEAR(c.depth_m, Z, 1e-12);
  EXPECT_NEAR(c.p_m, 0.5 * D, 1e-12);
  EXPECT_NEAR(c.R_m, std::hypot(0.5 * D, Z), 1e-12);
  EXPECT_NEAR(c.Q_m, 0.0, 1e-12);
  // Parallel and diverging lines of sight.
  EXPECT_FALSE(VergenceClosedForm(0.0, 0.0, 0.0, D).valid);
  const ClosedFormVergence div = VergenceClosedForm(-0.01, 0.005, 0.0, D);
  EXPECT_FALSE(div.valid);
  EXPECT_NE(div.reason.find("diverge"), std::string::npos);
  EXPECT_FALSE(VergenceClosedForm(std::nan(""), 0.1, 0.0, D).valid);
}

TEST(VergenceHeight, ClosedFormEqualsRefinedWithZeroResidualsAndPlanarGeometry) {
  const VergenceRig rig = DefaultRig();
  VergenceHeightOptions refined_opt, closed_opt;
  refined_opt.landmark_radius_m = 0.0;  // the points are points, not disks
  closed_opt.method = VergenceMethod::kClosedForm;
  const VergenceHeightEstimator refined(rig, VergenceNoise::FromEncoder(EncoderSpec::Profile("14bit")), refined_opt);
  const VergenceHeightEstimator closed(rig, VergenceNoise::FromEncoder(EncoderSpec::Profile("14bit")), closed_opt);
  const LandmarkMeasurement centred = At(Principal(rig), 0.01);
  for (double Z : {0.5, 1.0, 1.65, 3.0, 4.5}) {
    for (double x : {-0.3, 0.0, 0.2}) {
      for (double y : {0.0, 0.25}) {  // y = 0: the planar case of the paper; y != 0 is exact too
        const Eigen::Vector3d p_S(x, y, Z);
        const auto q1 = rig.head1.FixationAngles(p_S), q2 = rig.head2.FixationAngles(p_S);
        ASSERT_TRUE(q1 && q2);
        const HeadAngles q{*q1, *q2};
        const VergenceMeasurement r = refined.Estimate(true, centred, true, centred, q, Eigen::Matrix3d::Identity());
        const VergenceMeasurement c = closed.Estimate(true, centred, true, centred, q, Eigen::Matrix3d::Identity());
        ASSERT_TRUE(r.valid && c.valid) << r.reason << " / " << c.reason;
        EXPECT_LT((r.p_SL - p_S).norm(), 1e-9);
        EXPECT_LT((c.p_SL - p_S).norm(), 1e-9);
        EXPECT_NEAR(r.height_m, Z, 1e-9);  // level rig looking straight down: h = z_S
        EXPECT_NEAR(r.height_m, c.height_m, 1e-9);
        EXPECT_NEAR(r.closed_form_height_m, c.height_m, 1e-9);
      }
    }
  }
}

TEST(VergenceHeight, RefinedUsesThePixelResidualAndTheAttitude) {
  const VergenceRig rig = DefaultRig();
  VergenceHeightOptions o;
  o.landmark_radius_m = 0.0;
  const VergenceHeightEstimator est(rig, VergenceNoise::FromEncoder(EncoderSpec::Profile("14bit")), o);
  const PinholeCamera cam(rig.camera);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int k = 0; k < 50; ++k) {
    const Eigen::Matrix3d R_WB = RotZ(u(rng)) * RotY(0.1 * u(rng)) * RotX(0.1 * u(rng));
    const Eigen::Vector3d p_S(0.3 * u(rng), 0.3 * u(rng), 1.0 + 1.5 * (1 + u(rng)));
    // Heads pointed a few degrees off the landmark: the residual carries the rest.
    const auto q1 = rig.head1.FixationAngles(p_S), q2 = rig.head2.FixationAngles(p_S);
    ASSERT_TRUE(q1 && q2);
    const HeadAngles q{{q1->pan_rad + 0.05 * u(rng), q1->tilt_rad + 0.05 * u(rng)},
                       {q2->pan_rad + 0.05 * u(rng), q2->tilt_rad + 0.05 * u(rng)}};
    const auto px1 = cam.Project(rig.head1.X_SC(q.head1).inverse() * p_S);
    const auto px2 = cam.Project(rig.head2.X_SC(q.head2).inverse() * p_S);
    ASSERT_TRUE(px1 && px2);
    const VergenceMeasurement m = est.Estimate(true, At(*px1), true, At(*px2), q, R_WB);
    ASSERT_TRUE(m.valid) << m.reason;
    const Eigen::Matrix3d R_WS = R_WB * rig.X_BS.rotation();
    EXPECT_LT((m.p_SL - p_S).norm(), 1e-8);
    EXPECT_NEAR(m.height_m, -(R_WS * p_S).z(), 1e-8);
  }
}

// Monte Carlo of the error model the estimator assumes: encoder quantisation (uniform over a
// step), backlash (uniform over the dead band), Gaussian centroid noise, and cameras that point
// up to pointing_px off the landmark (uniform, independent per head and axis), as a tracking
// loop leaves them. Returns the RMSE; *analytic gets the RMS of the reported sigmas.
double MonteCarloSigma(const VergenceHeightEstimator& est, const ServoParams& servo, double Z, double pixel_sigma,
                       double pointing_px, double* analytic) {
  const VergenceRig& rig = est.rig();
  const PinholeCamera cam(rig.camera);
  const Eigen::Vector3d p_S(0.02, -0.03, Z);
  const auto q1 = rig.head1.FixationAngles(p_S), q2 = rig.head2.FixationAngles(p_S);
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> uq(-0.5, 0.5);
  std::normal_distribution<double> n(0.0, 1.0);
  double s2 = 0, sigma2 = 0;
  const int N = 4000;
  const double off = 2 * pointing_px / rig.camera.fx_px;
  auto noisy = [&](double a) { return a + servo.encoder_step_rad * uq(rng) + servo.backlash_rad * uq(rng); };
  for (int k = 0; k < N; ++k) {
    const HeadAngles cam_q{{q1->pan_rad + off * uq(rng), q1->tilt_rad + off * uq(rng)},
                           {q2->pan_rad + off * uq(rng), q2->tilt_rad + off * uq(rng)}};
    const Eigen::Vector2d px1 = *cam.Project(rig.head1.X_SC(cam_q.head1).inverse() * p_S);
    const Eigen::Vector2d px2 = *cam.Project(rig.head2.X_SC(cam_q.head2).inverse() * p_S);
    const HeadAngles m{{noisy(cam_q.head1.pan_rad), noisy(cam_q.head1.tilt_rad)},
                       {noisy(cam_q.head2.pan_rad), noisy(cam_q.head2.tilt_rad)}};
    const Eigen::Vector2d e1(n(rng), n(rng)), e2(n(rng), n(rng));
    const VergenceMeasurement v = est.Estimate(true, At(px1 + pixel_sigma * e1, pixel_sigma), true,
                                               At(px2 + pixel_sigma * e2, pixel_sigma), m, Eigen::Matrix3d::Identity());
    EXPECT_TRUE(v.valid);
    s2 += (v.height_m - Z) * (v.height_m - Z);
    sigma2 += v.sigma_height_m * v.sigma_height_m;
  }
  *analytic = std::sqrt(sigma2 / N);
  return std::sqrt(s2 / N);
}

TEST(VergenceHeight, AnalyticSigmaMatchesMonteCarlo) {
  const VergenceRig rig = DefaultRig();
  for (const char* profile : {"14bit", "ax12"}) {
    const ServoParams servo = ServoParams::Profile(profile);
    VergenceNoise noise = VergenceNoise::FromEncoder(servo.encoder());
    noise.pixel_sigma_floor_px = 0.0;
    VergenceHeightOptions ro, co;
    ro.landmark_radius_m = 0.0;
    co.method = VergenceMethod::kClosedForm;
    co.landmark_radius_m = 0.0;  // points, not disks
    const VergenceHeightEstimator refined(rig, noise, ro), closed(rig, noise, co);
    for (double Z : {0.5, 1.65, 4.5}) {
      double analytic = 0;
      const double mc = MonteCarloSigma(refined, servo, Z, 0.05, 0.0, &analytic);
      EXPECT_NEAR(analytic / mc, 1.0, 0.08) << profile << " refined Z " << Z << ": " << analytic << " vs " << mc;
      // The closed form ignores the pointing residual (here up to 1 px) and counts it in its
      // sigma; the refined estimator uses it and is unaffected.
      const double mc_c = MonteCarloSigma(closed, servo, Z, 0.05, 1.0, &analytic);
      EXPECT_NEAR(analytic / mc_c, 1.0, 0.15) << profile << " closed Z " << Z << ": " << analytic << " vs " << mc_c;
      const double mc_r = MonteCarloSigma(refined, servo, Z, 0.05, 1.0, &analytic);
      EXPECT_NEAR(analytic / mc_r, 1.0, 0.08) << profile << " refined, off axis, Z " << Z;
      EXPECT_LT(mc_r, mc_c) << profile << " Z " << Z;
    }
  }
}

TEST(VergenceHeight, MissingLandmarkOrDegenerateGeometryIsInvalidWithAReason) {
  const VergenceRig rig = DefaultRig();
  const VergenceHeightEstimator est(rig, VergenceNoise::FromEncoder(EncoderSpec::Profile("14bit")));
  const LandmarkMeasurement c = At(Principal(rig));
  const HeadAngles verging{{0.04, 0.0}, {0.04, 0.0}};
  const VergenceMeasurement miss = est.Estimate(true, c, false, c, verging, Eigen::Matrix3d::Identity());
  EXPECT_FALSE(miss.valid);
  EXPECT_NE(miss.reason.find("head 2"), std::string::npos) << miss.reason;
  EXPECT_EQ(miss.ToHeightEstimate(5).reason, miss.reason);
  EXPECT_EQ(miss.ToHeightEstimate(5).h_m, 0.0);
  const HeadAngles parallel{{0.0, 0.0}, {0.0, 0.0}};
  const VergenceMeasurement par = est.Estimate(true, c, true, c, parallel, Eigen::Matrix3d::Identity());
  EXPECT_FALSE(par.valid);
  EXPECT_NE(par.reason.find("parallel"), std::string::npos) << par.reason;
  const HeadAngles diverging{{-0.05, 0.0}, {-0.05, 0.0}};
  const VergenceMeasurement div = est.Estimate(true, c, true, c, diverging, Eigen::Matrix3d::Identity());
  EXPECT_FALSE(div.valid);
  EXPECT_NE(div.reason.find("diverge"), std::string::npos) << div.reason;
  const HeadAngles bad{{std::nan(""), 0.0}, {0.04, 0.0}};
  EXPECT_FALSE(est.Estimate(true, c, true, c, bad, Eigen::Matrix3d::Identity()).valid);
  VergenceHeightOptions co;
  co.method = VergenceMethod::kClosedForm;
  const VergenceHeightEstimator closed(rig, VergenceNoise{}, co);
  EXPECT_FALSE(closed.Estimate(true, c, true, c, diverging, Eigen::Matrix3d::Identity()).valid);
  VergenceNoise neg;
  neg.encoder_sigma_rad = -1;
  EXPECT_THROW(VergenceHeightEstimator(rig, neg), std::invalid_argument);
}

TEST(VergenceHeight, RefinedSharesTheClosedFormsDegeneracyTest) {
  // Nearly parallel lines of sight (the closed form: degenerate): encoders at 1e-6 rad and the
  // landmark a few thousandths of a pixel off centre, so the rays meet kilometres away. The
  // refined estimator used to triangulate them into a valid height.
  const VergenceRig rig = DefaultRig();
  const VergenceHeightEstimator refined(rig, VergenceNoise::FromEncoder(EncoderSpec::Profile("14bit")));
  const HeadAngles near_parallel{{1e-6, 0.0}, {1e-6, 0.0}};
  EXPECT_FALSE(VergenceClosedForm(1e-6, 1e-6, 0.0, rig.separation_m()).valid);
  for (const double dx : {0.0, 0.002, 0.01}) {
    const VergenceMeasurement m = refined.Estimate(true, At(Principal(rig) + Eigen::Vector2d(dx, 0), 0.1), true,
                                                   At(Principal(rig) - Eigen::Vector2d(dx, 0), 0.1), near_parallel,
                                                   Eigen::Matrix3d::Identity());
    EXPECT_FALSE(m.valid) << dx << ": h " << m.height_m;
    EXPECT_NE(m.reason.find("parallel"), std::string::npos) << m.reason;
  }
  // The closed form's test is about heights, not exact zeros: lines of sight that meet beyond
  // any plausible height are degenerate.
  const double D = rig.separation_m();
  EXPECT_FALSE(VergenceClosedForm(0.5 * D / 2000.0, 0.5 * D / 2000.0, 0.0, D).valid);
  EXPECT_TRUE(VergenceClosedForm(0.5 * D / 500.0, 0.5 * D / 500.0, 0.0, D).valid);
}

TEST(VergenceHeight, RenderedHeadsGiveTheHeight) {
  Config config;
  const Scene scene = Scene::FromConfig(config);
  const VergenceRig rig = config.MakeVergenceRig();
  const VergencePairSimulator sim(rig, SensorModel::FromConfig(config.sensor));
  const HeadServos servos = HeadServos::FromProfile("14bit");
  const LandmarkTracker tracker(config.hsv);
  const VergenceHeightEstimator est(rig, VergenceNoise::FromEncoder(servos.joint[0].encoder()));
  for (double h : {0.5, 1.65, 3.0}) {
    const RigidTransform X_WB = BodyPoseForRigHeight(rig.X_BS, 0.03, -0.02, h, 0.02, -0.015, 0.3);
    const RigidTransform X_WS = X_WB * rig.X_BS;
    const Eigen::Vector3d p_SL = X_WS.inverse() * Eigen::Vector3d::Zero();
    const auto q1 = rig.head1.FixationAngles(p_SL), q2 = rig.head2.FixationAngles(p_SL);
    ASSERT_TRUE(q1 && q2);
    const ServoHeadsState heads = ServoHeadsAt({*q1, *q2});
    const FramePair pair = sim.Render(scene, X_WB, TrueHeadAngles(heads), MeasuredHeadAngles(heads, servos), 0,
                                      static_cast<std::uint64_t>(h * 100));
    TrackerState s1, s2;
    const TrackResult t1 = tracker.Step(pair.left, 0, &s1), t2 = tracker.Step(pair.right, 0, &s2);
    const VergenceMeasurement m = est.Estimate(t1.found, t1.landmark, t2.found, t2.landmark, *pair.measured,
                                               X_WB.rotation());
    ASSERT_TRUE(m.valid) << m.reason;
    EXPECT_LT(std::abs(m.height_m - pair.truth->height_m), std::max(0.002, 4 * m.sigma_height_m)) << "h " << h;
    EXPECT_GT(m.sigma_height_m, 0.0);
  }
}

}  // namespace
}  // namespace qs
