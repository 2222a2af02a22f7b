#include "core/geometry/disk_image.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "core/geometry/rigs.h"
#include "core/geometry/rotation.h"

namespace qs {
namespace {

RigidTransform CameraOver(double x, double y, double h, double roll, double pitch, double yaw) {
  // A camera looking down (the stereo rig's mount) with a body attitude.
  const RigidTransform X_WB(RotationFromEulerZyx({roll, pitch, yaw}), Eigen::Vector3d(x, y, h));
  return X_WB * DownLookingMount();
}

TEST(ImageOfDisk, LevelCameraSeesACircleOfRadiusFROverH) {
  const PinholeCamera cam{CameraIntrinsics{}};
  for (double h : {0.5, 1.65, 4.5}) {
    const DiskImage d = ImageOfDisk(cam, CameraOver(0, 0, h, 0, 0, 0), Eigen::Vector3d::Zero(), 0.1);
    ASSERT_TRUE(d.valid);
    EXPECT_TRUE(d.in_image);
    EXPECT_NEAR(d.radius_px, cam.intrinsics().fx_px * 0.1 / h, 1e-7);
    EXPECT_NEAR((d.centroid_px - d.center_px).norm(), 0.0, 1e-8);
    EXPECT_NEAR(d.center_px.x(), 319.5, 1e-9);
    EXPECT_NEAR(d.depth_m, h, 1e-12);
  }
}

TEST(ImageOfDisk, AgreesWithTheExactConicWithoutDistortion) {
  const CameraIntrinsics k;
  const PinholeCamera cam(k);
  std::mt19937 rng(17);
  std::uniform_real_distribution<double> off(-0.4, 0.4), ang(-0.3, 0.3), yaw(-3.1, 3.1), hgt(0.5, 4.5);
  for (int i = 0; i < 50; ++i) {
    const RigidTransform X_WC = CameraOver(off(rng), off(rng), hgt(rng), ang(rng), ang(rng), yaw(rng));
    const DiskImage d = ImageOfDisk(cam, X_WC, Eigen::Vector3d::Zero(), 0.1);
    const auto e = ConicImageOfCircle(k, X_WC, Eigen::Vector3d::Zero(), 0.1);
    ASSERT_TRUE(d.valid && e);
    EXPECT_NEAR((d.centroid_px - e->center_px).norm(), 0.0, 1e-6) << i;
    EXPECT_NEAR(d.area_px2 / e->area_px2, 1.0, 1e-8) << i;
    // Oblique views put the centre's projection off the centroid of the image (not for level ones).
  }
  const RigidTransform oblique = CameraOver(0.3, 0, 1.0, 0, 0.35, 0);
  const DiskImage d = ImageOfDisk(cam, oblique, Eigen::Vector3d::Zero(), 0.1);
  EXPECT_GT((d.centroid_px - d.center_px).norm(), 0.05);
}

TEST(ImageOfDisk, DiskBehindTheCameraIsInvalid) {
  const PinholeCamera cam{CameraIntrinsics{}};
  // Camera looking up (rotated 180 deg about x from the down-looking mount).
  const RigidTransform X_WC = CameraOver(0, 0, 1.0, 3.14159265358979, 0, 0);
  EXPECT_FALSE(ImageOfDisk(cam, X_WC, Eigen::Vector3d::Zero(), 0.1).valid);
  // 5 cm over a 10 cm disk: all in front, but its image overflows the frame.
  const DiskImage close = ImageOfDisk(cam, CameraOver(0, 0, 0.05, 0, 0, 0), Eigen::Vector3d::Zero(), 0.1);
  EXPECT_TRUE(close.valid);
  EXPECT_FALSE(close.in_image);
}

}  // namespace
}  // namespace qs
