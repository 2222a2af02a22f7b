// SyncedPixel against the exact geometry: a fixed point on the floor seen by a camera on a rig
// that turns and moves between two exposures; the synced pixel of the second exposure is where
// the camera saw the point at the first. RigVelocityTracker against a rig of known velocity.
#include "core/pipeline/exposure_sync.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>

#include "core/geometry/rigs.h"
#include "core/geometry/rotation.h"

namespace qs {
namespace {

CameraIntrinsics Vga() {
  CameraIntrinsics k;
  k.width_px = 640;
  k.height_px = 480;
  k.fx_px = k.fy_px = 554.0;
  k.cx_px = 320.0;
  k.cy_px = 240.0;
  return k;
}

// The rig pose at time t (in W) for a constant body rate w_S (in S) and velocity v_W.
RigidTransform RigAt(const RigidTransform& X_WS0, const Eigen::Vector3d& w_S, const Eigen::Vector3d& v_W, double t) {
  const Eigen::Vector3d theta = w_S * t;
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  if (theta.norm() > 0) R = Eigen::AngleAxisd(theta.norm(), theta.normalized()).toRotationMatrix();
  return RigidTransform(X_WS0.rotation() * R, X_WS0.translation() + v_W * t);
}

TEST(ExposureSync, TheSyncedPixelIsWhereTheCameraSawThePointAtTheFirstExposure) {
  const PinholeCamera camera(Vga());
  StereoRig rig;
  rig.camera = Vga();
  const RigidTransform X_SC = rig.X_SCr();
  // The rig 4.5 m above the floor looking down (S's z down), slightly rolled.
  const RigidTransform X_WS0(RotX(3.14159265358979323846) * RotY(0.02), Eigen::Vector3d(0.1, -0.05, 4.5));
  const Eigen::Vector3d p_WQ(0.12, 0.03, 0.0);  // the landmark centre, on the floor
  const Eigen::Vector3d w_S(0.06, -0.09, 0.2);   // rad/s: a hover's roll, pitch and yaw rates
  const Eigen::Vector3d v_W(0.06, -0.04, 0.01);  // m/s
  const double dt = 0.028;                       // the second camera exposes 28 ms later

  const RigidTransform X_WS1 = RigAt(X_WS0, w_S, v_W, dt);
  const Eigen::Vector3d p_C0 = (X_WS0 * X_SC).inverse() * p_WQ;
  const Eigen::Vector3d p_C1 = (X_WS1 * X_SC).inverse() * p_WQ;
  const Eigen::Vector2d u0 = *camera.Project(p_C0), u1 = *camera.Project(p_C1);
  ASSERT_GT((u1 - u0).norm(), 1.0) << "the motion should move the image by a pixel or more";

  RigMotion motion;
  motion.has_rate = true;
  motion.w_S = w_S;
  motion.has_velocity = true;
  motion.v_S = X_WS0.rotation().transpose() * v_W;
  const std::optional<Eigen::Vector2d> synced = SyncedPixel(camera, X_SC, u1, p_C1.z(), motion, dt);
  ASSERT_TRUE(synced);
  // Constant rates over 28 ms: exact up to the rotation's effect on the velocity's direction.
  EXPECT_LT((*synced - u0).norm(), 0.01) << "u0 " << u0.transpose() << " u1 " << u1.transpose();

  // The rotation alone removes most of it; the translation is the rest.
  RigMotion rate_only = motion;
  rate_only.has_velocity = false;
  const Eigen::Vector2d rot = *SyncedPixel(camera, X_SC, u1, p_C1.z(), rate_only, dt);
  EXPECT_LT((rot - u0).norm(), (u1 - u0).norm() * 0.3);
  EXPECT_GT((rot - u0).norm(), 0.05);
  // A depth 10 % off changes the result only through the translation's part.
  const Eigen::Vector2d far = *SyncedPixel(camera, X_SC, u1, 1.1 * p_C1.z(), motion, dt);
  EXPECT_LT((far - u0).norm(), 0.1 * (rot - u0).norm() + 0.01);
  // No motion known: the pixel as it was.
  EXPECT_LT((*SyncedPixel(camera, X_SC, u1, p_C1.z(), RigMotion{}, dt) - u1).norm(), 1e-9);
  EXPECT_FALSE(SyncedPixel(camera, X_SC, u1, -1.0, motion, dt));
}

TEST(ExposureSync, RigMotionFromTheAttitudeTurnsTheBodyRateIntoTheRig) {
  AttitudeSample a;
  a.valid = true;
  a.has_rate = true;
  a.w_WB_B = Eigen::Vector3d(0.1, 0.2, 0.3);
  const RigidTransform X_BS = DownLookingMount();
  const RigMotion m = RigMotionFrom(a, X_BS.rotation(), std::nullopt);
  ASSERT_TRUE(m.has_rate);
  EXPECT_FALSE(m.has_velocity);
  EXPECT_LT((X_BS.rotation() * m.w_S - a.w_WB_B).norm(), 1e-12);
  a.has_rate = false;
  EXPECT_FALSE(RigMotionFrom(a, X_BS.rotation(), std::nullopt).has_rate);
}

TEST(ExposureSync, TheVelocityTrackerFollowsARigOfKnownVelocity) {
  RigVelocityTracker tracker;
  const Eigen::Vector3d p_WL(0.0, 0.0, 0.0), v_W(0.05, -0.03, 0.02);
  const Eigen::Matrix3d R_WS = RotX(3.14159265358979323846) * RotZ(0.3);
  EXPECT_FALSE(tracker.VelocityS(R_WS));
  for (int i = 0; i < 10; ++i) {
    const double t = i / 30.0;
    const Eigen::Vector3d p_WS = Eigen::Vector3d(0.1, 0.2, 1.5) + v_W * t;
    const Eigen::Vector3d p_SL = R_WS.transpose() * (p_WL - p_WS);
    tracker.Add(static_cast<std::int64_t>(std::llround(t * 1e9)), p_SL, R_WS);
  }
  const std::optional<Eigen::Vector3d> v_S = tracker.VelocityS(R_WS);
  ASSERT_TRUE(v_S);
  EXPECT_LT((R_WS * *v_S - v_W).norm(), 1e-9);
  // A gap longer than max_gap_s forgets the velocity.
  tracker.Add(static_cast<std::int64_t>(2e9), Eigen::Vector3d(0, 0, 1.5), R_WS);
  EXPECT_FALSE(tracker.VelocityS(R_WS));
}

}  // namespace
}  // namespace qs
