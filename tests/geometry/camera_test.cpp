#include "core/geometry/camera.h"

#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/calib3d.hpp>
#include <random>
#include <vector>

#include "core/geometry/rotation.h"

namespace qs {
namespace {

CameraIntrinsics DistortedWebcam() {
  CameraIntrinsics k = CameraIntrinsics::FromFov(640, 480, 60.0);
  k.cx_px = 322.7;
  k.cy_px = 236.1;
  k.fy_px = k.fx_px * 1.01;
  k.distortion = {-0.28, 0.09, 0.0012, -0.0007, -0.012};
  return k;
}

TEST(CameraIntrinsics, FromFovGivesTheWebcamOfDesign) {
  const CameraIntrinsics k = CameraIntrinsics::FromFov(640, 480, 60.0);
  EXPECT_NEAR(k.fx_px, 320.0 / std::tan(30.0 * M_PI / 180.0), 1e-12);
  EXPECT_DOUBLE_EQ(k.fx_px, k.fy_px);
  EXPECT_DOUBLE_EQ(k.cx_px, 319.5);
  EXPECT_DOUBLE_EQ(k.cy_px, 239.5);
  EXPECT_NEAR(k.fov_x_deg(), 60.0, 1e-12);
  // The in-class defaults are that same camera.
  const CameraIntrinsics d;
  EXPECT_NEAR(d.fx_px, k.fx_px, 1e-9);
  EXPECT_DOUBLE_EQ(d.cx_px, k.cx_px);
  // A ray through the right edge of the image (u = W - 0.5) is 30 deg off-axis.
  const PinholeCamera cam(k);
  const auto ray = cam.PixelRay({639.5, 239.5});
  ASSERT_TRUE(ray);
  EXPECT_NEAR(std::atan2(ray->x(), ray->z()) * 180.0 / M_PI, 30.0, 1e-9);
}

TEST(CameraIntrinsics, ValidateNamesTheField) {
  CameraIntrinsics k;
  k.fx_px = -1;
  try {
    k.Validate("camera.");
    FAIL() << "negative focal length accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("camera.fx_px"), std::string::npos) << e.what();
  }
  k = CameraIntrinsics{};
  k.cy_px = 1000;  // more than one image height below the image
  EXPECT_THROW(k.Validate(), std::invalid_argument);
  k = CameraIntrinsics{};
  k.distortion.k2 = std::nan("");
  EXPECT_THROW(k.Validate(), std::invalid_argument);
  EXPECT_THROW(CameraIntrinsics::FromFov(640, 480, 180.0), std::invalid_argument);
  EXPECT_THROW(CameraIntrinsics::FromFov(0, 480, 60.0), std::invalid_argument);
  EXPECT_THROW(PinholeCamera{k}, std::invalid_argument);
}

TEST(PinholeCamera, AgreesWithCvProjectPoints) {
  const CameraIntrinsics k = DistortedWebcam();
  const PinholeCamera cam(k);
  const Eigen::Matrix3d R_CW = RotationFromEulerZyx({0.2, -0.1, 0.4});
  const Eigen::Vector3d p_CW(0.05, -0.02, 1.3);

  std::mt19937 rng(5);
  std::uniform_real_distribution<double> xy(-0.6, 0.6), z(-0.3, 0.5);
  std::vector<cv::Point3d> points_W;
  for (int i = 0; i < 500; ++i) points_W.emplace_back(xy(rng), xy(rng), z(rng));

  cv::Mat R_cv(3, 3, CV_64F), rvec;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) R_cv.at<double>(r, c) = R_CW(r, c);
  cv::Rodrigues(R_cv, rvec);
  const cv::Vec3d tvec(p_CW.x(), p_CW.y(), p_CW.z());
  std::vector<cv::Point2d> expected;
  cv::projectPoints(points_W, rvec, tvec, cv::Mat(k.ToOpenCvK()), cv::Mat(k.distortion.ToOpenCv()),
                    expected);

  int checked = 0;
  for (std::size_t i = 0; i < points_W.size(); ++i) {
    const Eigen::Vector3d p_W(points_W[i].x, points_W[i].y, points_W[i].z);
    const auto px = cam.Project(R_CW * p_W + p_CW);
    ASSERT_TRUE(px);
    EXPECT_NEAR(px->x(), expected[i].x, 1e-9);
    EXPECT_NEAR(px->y(), expected[i].y, 1e-9);
    ++checked;
  }
  EXPECT_EQ(checked, 500);
}

TEST(PinholeCamera, ProjectUnprojectRoundTripWithDistortion) {
  const PinholeCamera cam(DistortedWebcam());
  double worst_px = 0, worst_m = 0;
  for (double v = 0; v < 480; v += 7.3) {
    for (double u = 0; u < 640; u += 9.1) {
      const Eigen::Vector2d px(u, v);
      const auto p_C = cam.Unproject(px, 2.5);
      ASSERT_TRUE(p_C) << u << "," << v;
      EXPECT_DOUBLE_EQ(p_C->z(), 2.5);
      const auto back = cam.Project(*p_C);
      ASSERT_TRUE(back);
      worst_px = std::max(worst_px, (*back - px).norm());
      const auto ray = cam.PixelRay(px);
      ASSERT_TRUE(ray);
      EXPECT_NEAR(ray->norm(), 1.0, 1e-12);
      worst_m = std::max(worst_m, (*ray * (2.5 / ray->z()) - *p_C).norm());
    }
  }
  EXPECT_LT(worst_px, 1e-9);
  EXPECT_LT(worst_m, 1e-12);
}

TEST(PinholeCamera, UndistortAgreesWithOpenCv) {
  const CameraIntrinsics k = DistortedWebcam();
  const PinholeCamera cam(k);
  std::vector<cv::Point2d> pixels, undistorted;
  for (double v = 5; v < 480; v += 40) {
    for (double u = 5; u < 640; u += 40) pixels.emplace_back(u, v);
  }
  cv::undistortPoints(pixels, undistorted, cv::Mat(k.ToOpenCvK()), cv::Mat(k.distortion.ToOpenCv()),
                      cv::noArray(), cv::noArray(),
                      cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 200, 1e-15));
  for (std::size_t i = 0; i < pixels.size(); ++i) {
    const auto x_n = cam.Undistort(cam.PixelToNormalized({pixels[i].x, pixels[i].y}));
    ASSERT_TRUE(x_n);
    EXPECT_NEAR(x_n->x(), undistorted[i].x, 1e-7);
    EXPECT_NEAR(x_n->y(), undistorted[i].y, 1e-7);
  }
}

TEST(PinholeCamera, DistortJacobianMatchesFiniteDifferences) {
  const PinholeCamera cam(DistortedWebcam());
  for (const Eigen::Vector2d& x : {Eigen::Vector2d(0.1, -0.2), Eigen::Vector2d(-0.5, 0.33),
                                  Eigen::Vector2d(0.0, 0.0)}) {
    const double h = 1e-6;
    Eigen::Matrix2d J_num;
    J_num.col(0) = (cam.Distort(x + Eigen::Vector2d(h, 0)) - cam.Distort(x - Eigen::Vector2d(h, 0))) / (2 * h);
    J_num.col(1) = (cam.Distort(x + Eigen::Vector2d(0, h)) - cam.Distort(x - Eigen::Vector2d(0, h))) / (2 * h);
    EXPECT_LT((cam.DistortJacobian(x) - J_num).cwiseAbs().maxCoeff(), 1e-8);
  }
}

TEST(PinholeCamera, DegenerateInputsGiveNoAnswer) {
  CameraIntrinsics k = CameraIntrinsics::FromFov(640, 480, 60.0);
  k.distortion.k1 = -0.5;  // r_d = r (1 - 0.5 r^2) peaks at r_d = 0.544
  const PinholeCamera cam(k);
  EXPECT_FALSE(cam.Project({0.1, 0.1, 0.0}));   // on the camera plane
  EXPECT_FALSE(cam.Project({0.1, 0.1, -1.0}));  // behind
  EXPECT_FALSE(cam.Project({std::nan(""), 0.0, 1.0}));
  EXPECT_FALSE(cam.Undistort({0.6, 0.0}));  // no normalized point distorts this far out
  EXPECT_TRUE(cam.Undistort({0.5, 0.0}));
  EXPECT_FALSE(cam.Unproject({320, 240}, 0.0));
  EXPECT_FALSE(cam.Unproject({320, 240}, -1.0));
  EXPECT_TRUE(cam.InImage({-0.5, 479.5}));
  EXPECT_FALSE(cam.InImage({-0.6, 100}));
  EXPECT_FALSE(cam.InImage({10, 10}, 11.0));
}

}  // namespace
}  // namespace qs
