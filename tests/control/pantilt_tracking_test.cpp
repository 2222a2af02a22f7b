#include "core/control/pantilt_tracking.h"

#include <gtest/gtest.h>

#include <random>

#include "core/config/config.h"
#include "core/sim/servo_heads.h"

namespace qs {
namespace {

struct Loop {
  VergenceRig rig = Config().MakeVergenceRig();
  PinholeCamera cam{rig.camera};
  HeadServos servos;
  ServoHeadsState heads;
  PanTiltTrackingState s1, s2;
  PanTiltTrackingParams params;
  std::mt19937 rng{1};
  double pixel_noise = 0.02;

  Loop(const std::string& profile, const HeadAngles& start) : servos(HeadServos::FromProfile(profile)) {
    heads = ServoHeadsAt(start);
    s1.command = start.head1;
    s2.command = start.head2;
  }

  // One 30 Hz frame: the cameras see p_S at their true angles; the laws command from the
  // encoders; the servos move for one frame. Returns the pixel errors before the move.
  std::pair<PanTiltTrackingOutput, PanTiltTrackingOutput> Step(const Eigen::Vector3d& p_S, bool visible = true) {
    const double dt = 1.0 / 30;
    std::normal_distribution<double> n(0, pixel_noise);
    const HeadAngles truth = TrueHeadAngles(heads), meas = MeasuredHeadAngles(heads, servos);
    const auto px1 = cam.Project(rig.head1.X_SC(truth.head1).inverse() * p_S);
    const auto px2 = cam.Project(rig.head2.X_SC(truth.head2).inverse() * p_S);
    const bool in1 = visible && px1 && cam.InImage(*px1), in2 = visible && px2 && cam.InImage(*px2);
    const Eigen::Vector2d noise(n(rng), n(rng));
    const auto o1 = StepPanTiltTracking(&s1, rig.head1, cam, in1, in1 ? Eigen::Vector2d(*px1 + noise) : Eigen::Vector2d::Zero(),
                                        meas.head1, dt, params);
    const auto o2 = StepPanTiltTracking(&s2, rig.head2, cam, in2, in2 ? Eigen::Vector2d(*px2 - noise) : Eigen::Vector2d::Zero(),
                                        meas.head2, dt, params);
    heads = StepServoHeads(heads, {o1.command, o2.command}, dt, servos);
    return {o1, o2};
  }
};

// The stated convergence time: from any start with the landmark in view (up to 20 deg off its
// axis), both heads settle within 1 px in 20 frames (0.67 s at 30 Hz), and stay.
TEST(PanTiltTracking, ConvergesFromAnyStartWithTheLandmarkInView) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1, 1);
  for (const char* profile : {"14bit", "ax12", "ideal"}) {
    for (int trial = 0; trial < 12; ++trial) {
      const Eigen::Vector3d p_S(0.3 * u(rng), 0.3 * u(rng), 1.0 + 1.5 * (1 + u(rng)));
      const Loop probe("ideal", {});
      const auto q1 = probe.rig.head1.FixationAngles(p_S), q2 = probe.rig.head2.FixationAngles(p_S);
      const double off = 0.35;  // rad: about 20 deg, the landmark still inside the 60 deg view
      Loop loop(profile, {{q1->pan_rad + off * u(rng), q1->tilt_rad + 0.7 * off * u(rng)},
                          {q2->pan_rad + off * u(rng), q2->tilt_rad + 0.7 * off * u(rng)}});
      int settled_at = -1;
      double worst_after = 0;
      for (int k = 0; k < 60; ++k) {
        const auto [o1, o2] = loop.Step(p_S);
        ASSERT_NE(o1.status, HeadTrackingStatus::kLost);
        const double e = std::max(o1.error_px, o2.error_px);
        if (settled_at < 0 && o1.status == HeadTrackingStatus::kSettled && o2.status == HeadTrackingStatus::kSettled)
          settled_at = k;
        if (k >= 20) worst_after = std::max(worst_after, e);
      }
      EXPECT_GE(settled_at, 0) << profile << " trial " << trial;
      EXPECT_LE(settled_at, 20) << profile << " trial " << trial;
      EXPECT_LT(worst_after, 1.0) << profile << " trial " << trial;
    }
  }
}

TEST(PanTiltTracking, FollowsAMovingLandmarkWithFeedforward) {
  const Loop probe("ideal", {});
  Eigen::Vector3d p_S(-0.2, 0.0, 1.5);
  const auto q1 = probe.rig.head1.FixationAngles(p_S), q2 = probe.rig.head2.FixationAngles(p_S);
  double worst_ff = 0, worst_plain = 0;
  for (double ff : {1.0, 0.0}) {
    Loop loop("14bit", {*q1, *q2});
    loop.params.feedforward_frames = ff;
    for (int k = 0; k < 90; ++k) {
      const Eigen::Vector3d p = p_S + Eigen::Vector3d(0.6 * k / 30.0, 0, 0);  // 0.6 m/s across: 7 px per frame
      const auto [o1, o2] = loop.Step(p);
      if (k > 30) (ff > 0 ? worst_ff : worst_plain) = std::max(ff > 0 ? worst_ff : worst_plain, std::max(o1.error_px, o2.error_px));
    }
  }
  EXPECT_LT(worst_ff, 3.0);
  EXPECT_LT(worst_ff, 0.5 * worst_plain);
}

TEST(PanTiltTracking, ReportsLostAfterMissesAndResumes) {
  const Loop probe("ideal", {});
  const Eigen::Vector3d p_S(0.0, 0.0, 2.0);
  Loop loop("14bit", {*probe.rig.head1.FixationAngles(p_S), *probe.rig.head2.FixationAngles(p_S)});
  EXPECT_EQ(loop.s1.status, HeadTrackingStatus::kSearching);
  for (int k = 0; k < 5; ++k) loop.Step(p_S);
  EXPECT_EQ(loop.s1.status, HeadTrackingStatus::kSettled);
  const JointAngles held = loop.s1.command;
  PanTiltTrackingOutput o;
  for (int k = 0; k < loop.params.lost_after_frames; ++k) o = loop.Step(p_S, false).first;
  EXPECT_EQ(o.status, HeadTrackingStatus::kLost);
  EXPECT_EQ(o.command.pan_rad, held.pan_rad);
  o = loop.Step(p_S).first;
  EXPECT_EQ(o.status, HeadTrackingStatus::kTracking);
  PanTiltTrackingParams bad;
  bad.gain = 2.5;
  EXPECT_THROW(bad.Validate(), std::invalid_argument);
}

}  // namespace
}  // namespace qs
