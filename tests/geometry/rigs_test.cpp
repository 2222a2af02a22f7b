#include "core/geometry/rigs.h"

#include <gtest/gtest.h>

#include <cmath>

#include "core/geometry/rotation.h"

namespace qs {
namespace {

TEST(DownLookingMount, LooksAtTheFloorWithTheImageTopForward) {
  const RigidTransform X_BS = DownLookingMount();
  EXPECT_TRUE(IsRotation(X_BS.rotation()));
  EXPECT_LT((X_BS.rotation() * Eigen::Vector3d::UnitZ() - (-Eigen::Vector3d::UnitZ())).norm(), 1e-15);
  // Image "up" (-y_S) points along the nose (+x_B).
  EXPECT_LT((X_BS.rotation() * -Eigen::Vector3d::UnitY() - Eigen::Vector3d::UnitX()).norm(), 1e-15);
}

TEST(StereoRig, FloorPointLandsOnThePredictedPixelsInBothCameras) {
  StereoRig rig;  // 640x480, 60 deg, b = 0.15 m, looking down
  rig.Validate();
  const double h = 1.65, f = rig.camera.fx_px, b = rig.baseline_m;
  const RigidTransform X_WB(Eigen::Vector3d(0, 0, h));  // level, yaw 0
  const Eigen::Vector3d p_WQ(0.2, -0.1, 0.0);           // on the floor: 0.2 m ahead, 0.1 m right
  const Eigen::Vector3d p_SQ = (X_WB * rig.X_BS).inverse() * p_WQ;
  // x_S = -y_B = 0.1 (right), y_S = -x_B = -0.2 (up in the image), z_S = h.
  EXPECT_LT((p_SQ - Eigen::Vector3d(0.1, -0.2, h)).norm(), 1e-15);

  const StereoRig::PixelPair px = rig.Project(p_SQ);
  ASSERT_TRUE(px.left && px.right);
  EXPECT_NEAR(px.left->x(), 319.5 + f * (0.1 + b / 2) / h, 1e-9);
  EXPECT_NEAR(px.right->x(), 319.5 + f * (0.1 - b / 2) / h, 1e-9);
  EXPECT_NEAR(px.left->y(), 239.5 - f * 0.2 / h, 1e-9);
  EXPECT_NEAR(px.right->y(), px.left->y(), 1e-12);  // rectified: same row
  const double d = px.left->x() - px.right->x();
  EXPECT_NEAR(d, rig.DisparityAtDepth(h), 1e-9);
  EXPECT_NEAR(d, f * b / h, 1e-9);
  EXPECT_NEAR(*rig.DepthFromDisparity(d), h, 1e-12);
}

TEST(StereoRig, InvalidDisparityAndBaseline) {
  StereoRig rig;
  EXPECT_FALSE(rig.DepthFromDisparity(0.0));
  EXPECT_FALSE(rig.DepthFromDisparity(-3.0));
  EXPECT_FALSE(rig.DepthFromDisparity(std::nan("")));
  EXPECT_FALSE(rig.Project({0, 0, -1.0}).left);
  rig.baseline_m = 0.0;
  try {
    rig.Validate("stereo.");
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("stereo.baseline_m"), std::string::npos);
  }
}

TEST(VergenceRig, FixationAnglesAreThePapersGeometry) {
  const double D = 0.15;
  const VergenceRig rig = VergenceRig::Symmetric(CameraIntrinsics{}, D);
  rig.Validate();
  EXPECT_NEAR(rig.separation_m(), D, 1e-15);
  for (const Eigen::Vector3d& p_SQ : {Eigen::Vector3d(0.0, 0.0, 1.65), Eigen::Vector3d(0.3, 0.0, 4.5),
                                     Eigen::Vector3d(-0.2, 0.25, 0.8), Eigen::Vector3d(0.05, -0.4, 2.0)}) {
    const auto q1 = rig.head1.FixationAngles(p_SQ);
    const auto q2 = rig.head2.FixationAngles(p_SQ);
    ASSERT_TRUE(q1 && q2);
    const double x = p_SQ.x(), Q = p_SQ.y(), Z = p_SQ.z();
    // Pan: tan a1 = p / Z with p = x + D/2 measured from head 1; tan a2 = (D - p) / Z.
    const double p = x + D / 2;
    EXPECT_NEAR(q1->pan_rad, std::atan2(p, Z), 1e-12);
    EXPECT_NEAR(q2->pan_rad, std::atan2(D - p, Z), 1e-12);
    // The paper's eq. 32 and 33: Z = D / (tan a1 + tan a2), Q = R tan a3, R = |(D - p, Z)|.
    EXPECT_NEAR(D / (std::tan(q1->pan_rad) + std::tan(q2->pan_rad)), Z, 1e-12);
    const double R = std::hypot(D - p, Z);
    EXPECT_NEAR(R * std::tan(q2->tilt_rad), Q, 1e-12);
    // Both heads see the point on their optical axis, at the principal point.
    const PinholeCamera cam(rig.camera);
    for (int i : {1, 2}) {
      const JointAngles q = i == 1 ? *q1 : *q2;
      const auto px = cam.Project(rig.head(i).X_SC(q).inverse() * p_SQ);
      ASSERT_TRUE(px);
      EXPECT_NEAR(px->x(), rig.camera.cx_px, 1e-9);
      EXPECT_NEAR(px->y(), rig.camera.cy_px, 1e-9);
    }
  }
}

TEST(VergenceRig, FixationWithTheCameraOffFromThePivot) {
  VergenceRig rig = VergenceRig::Symmetric(CameraIntrinsics{}, 0.15);
  rig.head1.X_HC = RigidTransform(Eigen::Vector3d(0.01, 0.02, 0.03));  // lens ahead of and beside the pivot
  rig.Validate();
  const Eigen::Vector3d p_SQ(0.1, 0.2, 1.2);
  const auto q = rig.head1.FixationAngles(p_SQ);
  ASSERT_TRUE(q);
  const Eigen::Vector3d p_CQ = rig.head1.X_SC(*q).inverse() * p_SQ;
  EXPECT_GT(p_CQ.z(), 0.0);
  EXPECT_LT(p_CQ.head<2>().norm() / p_CQ.z(), 1e-12);
  // The offset changes the answer: the pivot-only formula would be off by milliradians.
  EXPECT_GT(std::abs(q->pan_rad - std::atan2(p_SQ.x() + 0.075, p_SQ.z())), 1e-3);
}

TEST(VergenceRig, ValidateRejectsBadHeads) {
  VergenceRig rig = VergenceRig::Symmetric(CameraIntrinsics{}, 0.15);
  rig.head2.tilt_axis_P = Eigen::Vector3d(0, 1, 0);  // parallel to its pan axis
  EXPECT_THROW(rig.Validate(), std::invalid_argument);
  rig = VergenceRig::Symmetric(CameraIntrinsics{}, 0.15);
  rig.head1.pan_axis_S = Eigen::Vector3d(0, 2, 0);
  try {
    rig.Validate("vergence.");
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("vergence.head1.pan_axis_S"), std::string::npos) << e.what();
  }
  rig = VergenceRig::Symmetric(CameraIntrinsics{}, 0.0);
  EXPECT_THROW(rig.Validate(), std::invalid_argument);
  EXPECT_FALSE(VergenceRig::Symmetric(CameraIntrinsics{}, 0.15).head1.FixationAngles({-0.075, 0, 0}));
  EXPECT_THROW(rig.head(3), std::invalid_argument);
}

}  // namespace
}  // namespace qs
