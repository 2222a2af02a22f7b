#include "core/sim/renderer.h"

#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#include <array>
#include <random>

#include "core/geometry/rigs.h"
#include "core/geometry/rotation.h"
#include "core/geometry/disk_image.h"

namespace qs {
namespace {

RigidTransform CameraOver(double x, double y, double h, double roll, double pitch, double yaw) {
  const RigidTransform X_WB(RotationFromEulerZyx({roll, pitch, yaw}), Eigen::Vector3d(x, y, h));
  return X_WB * DownLookingMount();
}

Scene CarpetScene() {
  Scene s;
  s.floor = FloorTexture::Generate(FloorPattern::kCarpet, 3, 512);
  s.lighting = Lighting::Indoor();
  return s;
}

CameraIntrinsics DistortedWebcam() {
  CameraIntrinsics k = CameraIntrinsics::FromFov(640, 480, 60.0);
  k.distortion = {-0.12, 0.03, 0.0005, -0.0003, 0.0};
  return k;
}

struct Moments {
  double area = 0;
  Eigen::Vector2d centroid = Eigen::Vector2d::Zero();
};

Moments CoverageMoments(const cv::Mat& coverage) {
  const cv::Moments m = cv::moments(coverage, false);
  Moments out;
  out.area = m.m00;
  if (m.m00 > 0) out.centroid = {m.m10 / m.m00, m.m01 / m.m00};
  return out;
}

// The landmark's rendered coverage against the geometry, over many poses and heights.
void CheckCoverageAgainstTruth(const CameraIntrinsics& k, std::uint32_t seed) {
  const CameraRenderer renderer(k);
  const Scene scene = CarpetScene();
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> hgt(0.5, 4.5), tilt(-0.2, 0.2), yaw(-3.1, 3.1), off(-0.12, 0.12);
  int checked = 0;
  double worst_centroid = 0, worst_area = 0;
  for (int i = 0; i < 40; ++i) {
    const double h = i < 3 ? std::array<double, 3>{0.5, 1.65, 4.5}[i] : hgt(rng);
    const RigidTransform X_WC = CameraOver(off(rng) * h, off(rng) * h, h, tilt(rng), tilt(rng), yaw(rng));
    const DiskImage truth = ImageOfDisk(renderer.camera(), X_WC, Eigen::Vector3d::Zero(), 0.1);
    if (!truth.in_image) continue;
    cv::Mat image, coverage;
    renderer.Render(scene, X_WC, SensorModel::Ideal(), 1, &image, &coverage);
    const Moments m = CoverageMoments(coverage);
    worst_centroid = std::max(worst_centroid, (m.centroid - truth.centroid_px).norm());
    worst_area = std::max(worst_area, std::abs(m.area / truth.area_px2 - 1.0));
    EXPECT_LT((m.centroid - truth.centroid_px).norm(), 0.05) << "pose " << i << " h " << h;
    EXPECT_LT(std::abs(m.area / truth.area_px2 - 1.0), 0.005) << "pose " << i << " h " << h;
    ++checked;
  }
  EXPECT_GE(checked, 30);
  ::testing::Test::RecordProperty("worst_centroid_px", std::to_string(worst_centroid));
  ::testing::Test::RecordProperty("worst_area_rel", std::to_string(worst_area));
}

TEST(CameraRenderer, LandmarkCoverageMatchesTheGeometry) { CheckCoverageAgainstTruth(CameraIntrinsics{}, 21); }

TEST(CameraRenderer, LandmarkCoverageMatchesTheGeometryWithDistortion) {
  CheckCoverageAgainstTruth(DistortedWebcam(), 22);
}

TEST(CameraRenderer, SmallDiskLandsWhereOpenCvProjectsItsCentre) {
  // Distortion applied consistently with core/geometry: a 1 cm disk at a known floor point.
  const CameraIntrinsics k = DistortedWebcam();
  const CameraRenderer renderer(k);
  Scene scene = CarpetScene();
  scene.landmark.radius_m = 0.01;
  const RigidTransform X_WC = CameraOver(0.1, -0.05, 0.9, 0.05, -0.08, 0.7);
  for (const Eigen::Vector2d& c : {Eigen::Vector2d(0.3, -0.2), Eigen::Vector2d(-0.25, 0.3), Eigen::Vector2d(0.0, 0.0)}) {
    scene.landmark.center_W = c;
    cv::Mat image, coverage;
    renderer.Render(scene, X_WC, SensorModel::Ideal(), 1, &image, &coverage);
    const RigidTransform X_CW = X_WC.inverse();
    cv::Mat R_cv(3, 3, CV_64F), rvec;
    for (int r = 0; r < 3; ++r)
      for (int q = 0; q < 3; ++q) R_cv.at<double>(r, q) = X_CW.rotation()(r, q);
    cv::Rodrigues(R_cv, rvec);
    const Eigen::Vector3d& t = X_CW.translation();
    std::vector<cv::Point2d> px;
    cv::projectPoints(std::vector<cv::Point3d>{{c.x(), c.y(), 0.0}}, rvec, cv::Vec3d(t.x(), t.y(), t.z()),
                      cv::Mat(k.ToOpenCvK()), cv::Mat(k.distortion.ToOpenCv()), px);
    const Moments m = CoverageMoments(coverage);
    EXPECT_NEAR(m.centroid.x(), px[0].x, 0.05);
    EXPECT_NEAR(m.centroid.y(), px[0].y, 0.05);
  }
}

TEST(CameraRenderer, SameSeedSameBytesOtherSeedOtherNoise) {
  const CameraRenderer renderer{CameraIntrinsics{}};
  const Scene scene = CarpetScene();
  const RigidTransform X_WC = CameraOver(0, 0, 1.65, 0.02, -0.03, 0.4);
  SensorModel sensor;
  cv::Mat a, b, c;
  renderer.Render(scene, X_WC, sensor, 42, &a);
  renderer.Render(scene, X_WC, sensor, 42, &b);
  renderer.Render(scene, X_WC, sensor, 43, &c);
  EXPECT_EQ(cv::norm(a, b, cv::NORM_INF), 0.0);
  EXPECT_GT(cv::norm(a, c, cv::NORM_L1), 0.0);
}

// A region render gives the whole frame's bytes inside the region (with noise, distortion, the
// landmark's supersampled edge and the horizon in view) and zero outside its aligned bounds.
TEST(CameraRenderer, RegionRenderHasTheWholeFramesBytes) {
  const CameraRenderer renderer(DistortedWebcam());
  const Scene scene = CarpetScene();
  SensorModel sensor;  // the default noisy sensor
  struct Case {
    RigidTransform X_WC;
    cv::Rect region;
  };
  const std::vector<Case> cases = {
      {CameraOver(0.02, -0.01, 1.5, 0.03, -0.02, 0.3), cv::Rect(261, 163, 127, 121)},  // the landmark
      {CameraOver(0.0, 0.0, 0.6, 0.0, 0.0, 1.0), cv::Rect(3, 0, 5, 480)},              // a thin strip
      {CameraOver(0.0, 0.0, 1.0, 1.2, 0.0, 0.0), cv::Rect(600, 400, 200, 200)},        // the horizon, clipped
  };
  for (const Case& c : cases) {
    cv::Mat whole, part, whole_cov, part_cov;
    renderer.Render(scene, c.X_WC, sensor, 77, &whole, &whole_cov);
    renderer.Render(scene, c.X_WC, sensor, 77, &part, &part_cov, nullptr, c.region);
    const cv::Rect r = c.region & cv::Rect(0, 0, whole.cols, whole.rows);
    EXPECT_EQ(cv::norm(whole(r), part(r), cv::NORM_INF), 0.0) << r;
    EXPECT_EQ(cv::norm(whole_cov(r), part_cov(r), cv::NORM_INF), 0.0) << r;
    // Outside the aligned columns and the region's rows: nothing drawn.
    const int u0 = r.x / 16 * 16, u1 = std::min(whole.cols, (r.x + r.width + 15) / 16 * 16);
    cv::Mat outside(whole.size(), CV_8U, cv::Scalar(255));
    outside(cv::Rect(u0, r.y, u1 - u0, r.height)).setTo(0);
    cv::Mat grey;
    cv::cvtColor(part, grey, cv::COLOR_BGR2GRAY);
    EXPECT_EQ(cv::countNonZero(grey & outside), 0) << r;
    EXPECT_GT(cv::countNonZero(grey(r)), r.area() / 2) << r;
  }
  // The landmark case really shows the landmark in the region.
  cv::Mat part, cov;
  renderer.Render(scene, cases[0].X_WC, sensor, 77, &part, &cov, nullptr, cases[0].region);
  EXPECT_GT(cv::sum(cov(cases[0].region))[0], 100.0);
}

TEST(CameraRenderer, NoiseHasTheModelledVariance) {
  // A uniform grey floor: the spread of the pixels is the sensor noise (and vignetting is off).
  const CameraRenderer renderer{CameraIntrinsics{}};
  Scene scene;
  scene.floor = FloorTexture::Uniform({0.5f, 0.5f, 0.5f});
  scene.landmark.center_W = {50.0, 50.0};  // out of view
  scene.lighting = Lighting{};
  SensorModel sensor = SensorModel::Ideal();
  sensor.read_noise_dn = 2.0;
  sensor.shot_noise_dn = 0.1;
  cv::Mat image;
  renderer.Render(scene, CameraOver(0, 0, 1.0, 0, 0, 0), sensor, 7, &image);
  cv::Scalar mean, stddev;
  cv::meanStdDev(image, mean, stddev);
  const double signal = 255.0 * 128.0 / 255.0;  // the texture's 8-bit albedo, 128 DN
  const double expected = std::sqrt(2.0 * 2.0 + 0.1 * signal);
  for (int c = 0; c < 3; ++c) {
    EXPECT_NEAR(mean[c], signal, 0.1);
    EXPECT_NEAR(stddev[c], expected, 0.03 * expected);
  }
  // The channels' noise is uncorrelated, and so are neighbouring pixels.
  cv::Mat f;
  image.convertTo(f, CV_32FC3);
  std::vector<cv::Mat> ch;
  cv::split(f - cv::Scalar(mean[0], mean[1], mean[2]), ch);
  auto corr = [](const cv::Mat& a, const cv::Mat& b) { return a.dot(b) / std::sqrt(a.dot(a) * b.dot(b)); };
  EXPECT_LT(std::abs(corr(ch[0], ch[2])), 0.02);
  EXPECT_LT(std::abs(corr(ch[0], ch[1])), 0.02);
  EXPECT_LT(std::abs(corr(ch[1].colRange(0, 639), ch[1].colRange(1, 640))), 0.02);
  EXPECT_LT(std::abs(corr(ch[1].rowRange(0, 479), ch[1].rowRange(1, 480))), 0.02);
}

TEST(CameraRenderer, VignettingDarkensTheCorners) {
  const CameraRenderer renderer{CameraIntrinsics{}};
  Scene scene;
  scene.floor = FloorTexture::Uniform({0.6f, 0.6f, 0.6f});
  scene.landmark.center_W = {50.0, 50.0};
  SensorModel sensor = SensorModel::Ideal();
  sensor.vignetting = 0.3;
  cv::Mat image;
  renderer.Render(scene, CameraOver(0, 0, 1.0, 0, 0, 0), sensor, 7, &image);
  const double centre = image.at<cv::Vec3b>(240, 320)[1];
  const double corner = image.at<cv::Vec3b>(0, 0)[1];
  EXPECT_NEAR(corner / centre, 0.7, 0.01);
}

TEST(CameraRenderer, OutdoorIsBrighterWithLessContrast) {
  const CameraRenderer renderer{CameraIntrinsics{}};
  Scene indoor = CarpetScene(), outdoor = CarpetScene();
  outdoor.lighting = Lighting::Outdoor();
  const RigidTransform X_WC = CameraOver(0, 0, 2.0, 0, 0, 0);
  cv::Mat a, b;
  renderer.Render(indoor, X_WC, SensorModel::Ideal(), 1, &a);
  renderer.Render(outdoor, X_WC, SensorModel::Ideal(), 1, &b);
  cv::Scalar ma, sa, mb, sb;
  cv::meanStdDev(a, ma, sa);
  cv::meanStdDev(b, mb, sb);
  EXPECT_GT(mb[1], 1.3 * ma[1]);
  EXPECT_LT(sb[1] / mb[1], 0.9 * sa[1] / ma[1]);
}

TEST(CameraRenderer, JpegAndMotionBlurChangeTheImageModestly) {
  const CameraRenderer renderer{CameraIntrinsics{}};
  const Scene scene = CarpetScene();
  const RigidTransform X_WC = CameraOver(0, 0, 1.0, 0, 0, 0);
  cv::Mat exact, jpeg, blurred;
  SensorModel sensor = SensorModel::Ideal();
  renderer.Render(scene, X_WC, sensor, 1, &exact);
  sensor.jpeg_quality = 75;
  renderer.Render(scene, X_WC, sensor, 1, &jpeg);
  EXPECT_GT(cv::norm(exact, jpeg, cv::NORM_L1), 0.0);
  EXPECT_GT(cv::PSNR(exact, jpeg), 30.0);
  sensor.jpeg_quality = 0;
  sensor.motion_blur = true;
  sensor.exposure_time_s = 0.02;
  CameraMotion motion;
  motion.v_WC_W = {1.0, 0.0, 0.0};  // 1 m/s at 1 m: about 11 px of smear in 20 ms
  renderer.Render(scene, X_WC, sensor, 1, &blurred, nullptr, &motion);
  cv::Mat ge, gb;
  cv::Laplacian(exact, ge, CV_32F);
  cv::Laplacian(blurred, gb, CV_32F);
  EXPECT_LT(cv::norm(gb), 0.6 * cv::norm(ge));
}

TEST(CameraRenderer, RejectsACameraBelowTheFloorAndBadSensors) {
  const CameraRenderer renderer{CameraIntrinsics{}};
  const Scene scene = CarpetScene();
  cv::Mat image;
  try {
    renderer.Render(scene, CameraOver(0, 0, -0.1, 0, 0, 0), SensorModel{}, 1, &image);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("above the floor"), std::string::npos) << e.what();
  }
  SensorModel bad;
  bad.supersampling = 2;
  EXPECT_THROW(renderer.Render(scene, CameraOver(0, 0, 1, 0, 0, 0), bad, 1, &image), std::invalid_argument);
  EXPECT_THROW(CameraOver(0, std::nan(""), 1, 0, 0, 0), std::invalid_argument);
}

}  // namespace
}  // namespace qs
