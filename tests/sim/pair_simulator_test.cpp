#include "core/sim/pair_simulator.h"

#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/config/config.h"

namespace qs {
namespace {

const Scene& TestScene() {
  static const Scene scene = [] {
    Scene s;
    s.floor = FloorTexture::Generate(FloorPattern::kWood, 2, 512);
    s.lighting = Lighting::Indoor();
    return s;
  }();
  return scene;
}

// Centroid of the landmark-red pixels (OpenCV's HSV and inRange), grey-level blind.
Eigen::Vector2d RedCentroid(const cv::Mat& bgr) {
  cv::Mat hsv, lo, hi;
  cv::cvtColor(bgr, hsv, cv::COLOR_BGR2HSV);
  cv::inRange(hsv, cv::Scalar(170, 100, 60), cv::Scalar(179, 255, 255), lo);
  cv::inRange(hsv, cv::Scalar(0, 100, 60), cv::Scalar(10, 255, 255), hi);
  const cv::Moments m = cv::moments(lo | hi, true);
  return {m.m10 / m.m00, m.m01 / m.m00};
}

TEST(BodyPoseForRigHeight, PutsTheRigOriginAtTheHeight) {
  const RigidTransform X_BS = MountConfig{{0.05, -0.02, -0.08}, {0, 0, 0}}.X_BS();
  for (double h : {0.5, 1.65, 4.5}) {
    const RigidTransform X_WB = BodyPoseForRigHeight(X_BS, 0.2, -0.1, h, 0.1, -0.05, 1.0);
    const Eigen::Vector3d p_WS = (X_WB * X_BS).translation();
    EXPECT_NEAR(p_WS.z(), h, 1e-12);
    EXPECT_NEAR(p_WS.x(), 0.2, 1e-12);
    EXPECT_NEAR(p_WS.y(), -0.1, 1e-12);
  }
  EXPECT_THROW(BodyPoseForRigHeight(X_BS, 0, 0, -1.0, 0, 0, 0), std::invalid_argument);
  EXPECT_THROW(BodyPoseForRigHeight(X_BS, 0, 0, 1.0, std::nan(""), 0, 0), std::invalid_argument);
}

TEST(StereoPairSimulator, TrueDisparityIsFBOverZAndTheImagesAgree) {
  const Config config;
  const StereoRig rig = config.MakeStereoRig();
  const StereoPairSimulator sim(rig, SensorModel::Ideal());
  for (double h : {0.5, 1.65, 3.0, 4.5}) {
    const RigidTransform X_WB = BodyPoseForRigHeight(rig.X_BS, 0, 0, h, 0, 0, 0);
    const FramePair pair = sim.Render(TestScene(), X_WB, 123, 1);
    ASSERT_TRUE(pair.truth);
    const FramePairTruth& t = *pair.truth;
    EXPECT_EQ(pair.rig, RigKind::kStereo);
    EXPECT_EQ(pair.t_ns, 123);
    EXPECT_NEAR(t.height_m, h, 1e-12);
    EXPECT_NEAR(t.depth_m, h, 1e-12);
    EXPECT_NEAR(t.disparity_px, rig.camera.fx_px * rig.baseline_m / h, 1e-9);
    // A level rig sees the disk's image centroid displaced by exactly the disparity.
    EXPECT_NEAR(t.landmark_left.centroid_px.x() - t.landmark_right.centroid_px.x(), t.disparity_px, 1e-6);
    EXPECT_NEAR(t.landmark_left.centroid_px.y(), t.landmark_right.centroid_px.y(), 1e-9);
    // What the cameras actually show: the segmented red disk sits where the truth says.
    const Eigen::Vector2d cl = RedCentroid(pair.left), cr = RedCentroid(pair.right);
    EXPECT_NEAR(cl.x() - cr.x(), t.disparity_px, 0.1) << h;
    EXPECT_NEAR((cl - t.landmark_left.centroid_px).norm(), 0.0, 0.1) << h;
  }
}

TEST(StereoPairSimulator, PairsAreReproducibleAndTheTwoImagesHaveTheirOwnNoise) {
  const Config config;
  const StereoPairSimulator sim(config.MakeStereoRig(), SensorModel{});
  const RigidTransform X_WB = BodyPoseForRigHeight(config.MakeStereoRig().X_BS, 0, 0, 1.0, 0, 0, 0);
  const FramePair a = sim.Render(TestScene(), X_WB, 0, 9), b = sim.Render(TestScene(), X_WB, 0, 9);
  EXPECT_EQ(cv::norm(a.left, b.left, cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::norm(a.right, b.right, cv::NORM_INF), 0.0);
  EXPECT_NE(ImageSeed(9, 0), ImageSeed(9, 1));
  EXPECT_THROW(StereoPairSimulator(StereoRig{CameraIntrinsics{}, -0.1, DownLookingMount()}, SensorModel{}),
               std::invalid_argument);
}

TEST(VergencePairSimulator, FixatedHeadsSeeTheLandmarkAtThePrincipalPoint) {
  const Config config;
  const VergenceRig rig = config.MakeVergenceRig();
  const VergencePairSimulator sim(rig, SensorModel::Ideal());
  for (double h : {0.5, 1.95, 4.5}) {
    const RigidTransform X_WB = BodyPoseForRigHeight(rig.X_BS, 0.1, -0.05, h, 0.05, -0.03, 0.2);
    const Eigen::Vector3d p_SQ = (X_WB * rig.X_BS).inverse() * Eigen::Vector3d::Zero();
    HeadAngles q{*rig.head1.FixationAngles(p_SQ), *rig.head2.FixationAngles(p_SQ)};
    HeadAngles measured = q;
    measured.head1.pan_rad += 0.001;
    const FramePair pair = sim.Render(TestScene(), X_WB, q, measured, 5, 3);
    EXPECT_EQ(pair.rig, RigKind::kVergence);
    ASSERT_TRUE(pair.measured && pair.truth && pair.truth->heads);
    EXPECT_DOUBLE_EQ(pair.measured->head1.pan_rad, measured.head1.pan_rad);
    EXPECT_NEAR(pair.truth->heads->head2.tilt_rad, q.head2.tilt_rad, 0.0);
    for (const DiskImage* d : {&pair.truth->landmark_left, &pair.truth->landmark_right}) {
      EXPECT_NEAR(d->center_px.x(), rig.camera.cx_px, 1e-9);
      EXPECT_NEAR(d->center_px.y(), rig.camera.cy_px, 1e-9);
    }
    const Eigen::Vector2d cl = RedCentroid(pair.left), cr = RedCentroid(pair.right);
    EXPECT_NEAR((cl - pair.truth->landmark_left.centroid_px).norm(), 0.0, 0.1) << h;
    EXPECT_NEAR((cr - pair.truth->landmark_right.centroid_px).norm(), 0.0, 0.1) << h;
  }
}

// The simulator's MJPG effect is what each pair says it is: the sensor's quality in its field,
// each camera its own (RealisticSensor sets them apart), 0 when off; and the pixels are the
// uncompressed render through OpenCV's JPEG at exactly that quality.
TEST(PairSimulators, EachPairSaysTheJpegQualityEachCameraWentThrough) {
  const Config config;
  const StereoRig rig = config.MakeStereoRig();
  const RigidTransform X_WB = BodyPoseForRigHeight(rig.X_BS, 0, 0, 1.65, 0, 0, 0);
  const SensorModel clean = SensorModel::Ideal();
  SensorModel left = clean, right = clean;
  left.jpeg_quality = 60;
  right.jpeg_quality = 90;
  auto through_jpeg = [](const cv::Mat& image, int quality) {
    std::vector<std::uint8_t> bytes;
    cv::imencode(".jpg", image, bytes, {cv::IMWRITE_JPEG_QUALITY, quality});
    return cv::imdecode(bytes, cv::IMREAD_COLOR);
  };
  StereoPairSimulator stereo(rig, clean);
  const FramePair raw = stereo.Render(TestScene(), X_WB, 0, 5);
  EXPECT_EQ(raw.left_jpeg_quality, 0);
  EXPECT_EQ(raw.right_jpeg_quality, 0);
  stereo.set_sensors(left, right);
  const FramePair mjpg = stereo.Render(TestScene(), X_WB, 0, 5);
  EXPECT_EQ(mjpg.left_jpeg_quality, 60);
  EXPECT_EQ(mjpg.right_jpeg_quality, 90);
  EXPECT_EQ(cv::norm(mjpg.left, through_jpeg(raw.left, 60), cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::norm(mjpg.right, through_jpeg(raw.right, 90), cv::NORM_INF), 0.0);
  const FramePair unsynced = stereo.Render(TestScene(), PairExposure::Synchronised(X_WB, 0), 5);
  EXPECT_EQ(unsynced.left_jpeg_quality, 60);
  EXPECT_EQ(unsynced.right_jpeg_quality, 90);

  VergencePairSimulator heads(config.MakeVergenceRig(), clean);
  const HeadAngles q{};
  EXPECT_EQ(heads.Render(TestScene(), X_WB, q, q, 0, 5).right_jpeg_quality, 0);
  heads.set_sensors(right, left);
  const FramePair v = heads.Render(TestScene(), X_WB, q, q, 0, 5);
  EXPECT_EQ(v.left_jpeg_quality, 90);
  EXPECT_EQ(v.right_jpeg_quality, 60);
}

}  // namespace
}  // namespace qs
