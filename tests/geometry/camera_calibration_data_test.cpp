// The camera model against OpenCV on a real calibration: OpenCV's calibration sample output
// (../shared/data/calibration/opencv_samples/left_intrinsics.yml, strong radial distortion).
#include <gtest/gtest.h>

#include <opencv2/calib3d.hpp>
#include <opencv2/core/persistence.hpp>
#include <string>
#include <vector>

#include "core/geometry/camera.h"

namespace qs {
namespace {

CameraIntrinsics LoadLeftIntrinsics() {
  const std::string path = std::string(QS_DATA_DIR) + "/calibration/opencv_samples/left_intrinsics.yml";
  cv::FileStorage fs(path, cv::FileStorage::READ);
  EXPECT_TRUE(fs.isOpened()) << path;
  cv::Mat K, D;
  fs["camera_matrix"] >> K;
  fs["distortion_coefficients"] >> D;
  CameraIntrinsics k;
  k.width_px = static_cast<int>(fs["image_width"]);
  k.height_px = static_cast<int>(fs["image_height"]);
  k.fx_px = K.at<double>(0, 0);
  k.fy_px = K.at<double>(1, 1);
  k.cx_px = K.at<double>(0, 2);
  k.cy_px = K.at<double>(1, 2);
  k.distortion = {D.at<double>(0), D.at<double>(1), D.at<double>(2), D.at<double>(3), D.at<double>(4)};
  return k;
}

TEST(CameraCalibrationData, RealCalibrationProjectsLikeOpenCv) {
  const CameraIntrinsics k = LoadLeftIntrinsics();
  ASSERT_EQ(k.width_px, 640);
  const PinholeCamera cam(k);
  // Points on a plane 1 m ahead whose undistorted image covers the whole frame.
  std::vector<cv::Point3d> points;
  for (double y = -0.42; y <= 0.42; y += 0.04)
    for (double x = -0.6; x <= 0.6; x += 0.05) points.emplace_back(x, y, 1.0);
  std::vector<cv::Point2d> expected;
  cv::projectPoints(points, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), cv::Mat(k.ToOpenCvK()),
                    cv::Mat(k.distortion.ToOpenCv()), expected);
  for (std::size_t i = 0; i < points.size(); ++i) {
    const auto px = cam.Project({points[i].x, points[i].y, points[i].z});
    ASSERT_TRUE(px);
    EXPECT_NEAR(px->x(), expected[i].x, 1e-9);
    EXPECT_NEAR(px->y(), expected[i].y, 1e-9);
  }
}

TEST(CameraCalibrationData, EveryPixelOfTheRealCameraUndistortsAndRoundTrips) {
  const PinholeCamera cam(LoadLeftIntrinsics());
  double worst = 0;
  for (int v = 0; v < 480; v += 4) {
    for (int u = 0; u < 640; u += 4) {
      const auto p = cam.Unproject({u, v}, 1.0);
      ASSERT_TRUE(p) << u << "," << v;
      worst = std::max(worst, (*cam.Project(*p) - Eigen::Vector2d(u, v)).norm());
    }
  }
  EXPECT_LT(worst, 1e-9);
}

}  // namespace
}  // namespace qs
