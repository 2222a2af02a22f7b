#include "core/io/image_height.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/config/config.h"
#include "core/io/height_report.h"
#include "core/base/number_format.h"
#include "core/sim/pair_simulator.h"
#include "core/sim/servo.h"

namespace qs {
namespace {

struct World {
  Config config;
  Scene scene = Scene::FromConfig(config);
  StereoRig stereo = config.MakeStereoRig();
  VergenceRig vergence = config.MakeVergenceRig();
  StereoPairSimulator ssim{stereo, SensorModel::FromConfig(config.sensor)};
  VergencePairSimulator vsim{vergence, SensorModel::FromConfig(config.sensor)};
  ServoParams servo = ServoParams::Profile(config.vergence.servo_profile);

  FramePair Stereo(double h, double x = 0.0) const {
    return ssim.Render(scene, BodyPoseForRigHeight(stereo.X_BS, x, 0.01, h, 0.01, -0.02, 0.3), 0,
                       static_cast<std::uint64_t>(h * 100 + 3));
  }
  FramePair Vergence(double h) const {
    const RigidTransform X_WB = BodyPoseForRigHeight(vergence.X_BS, 0.02, -0.01, h, 0.0, 0.0, 0.2);
    const Eigen::Vector3d p_SL = (X_WB * vergence.X_BS).inverse() * Eigen::Vector3d::Zero();
    const HeadAngles q{*vergence.head1.FixationAngles(p_SL), *vergence.head2.FixationAngles(p_SL)};
    auto enc = [&](const JointAngles& j) {
      return JointAngles{MeasuredAngle(ServoAt(j.pan_rad), servo), MeasuredAngle(ServoAt(j.tilt_rad), servo)};
    };
    return vsim.Render(scene, X_WB, q, {enc(q.head1), enc(q.head2)}, 0, static_cast<std::uint64_t>(h * 100 + 5));
  }
};

const World& W() {
  static const World w;
  return w;
}

TEST(ImageHeight, RenderedStereoPairsGiveTheirHeight) {
  for (double h : {0.5, 1.65, 4.5}) {
    const FramePair p = W().Stereo(h);
    const ImageHeightResult r = StereoHeightFromImages(p.left, p.right, W().stereo, nullptr, W().config.hsv,
                                                       p.truth->X_WB.rotation());
    ASSERT_TRUE(r.valid) << r.reason;
    EXPECT_EQ(r.system, "stereo");
    // The stereo issue's accuracy: 5 mm at 1.65 m, 20 mm at 4.5 m (here one frame).
    EXPECT_LT(std::abs(r.h_m - p.truth->height_m), h < 2 ? 0.005 : 0.02) << "h " << h;
    ASSERT_TRUE(r.disparity_px && r.landmark_left && r.landmark_right);
    EXPECT_NEAR(*r.disparity_px, p.truth->disparity_px, 0.1);
    EXPECT_NEAR(r.landmark_left->cx_px, p.truth->landmark_left.centroid_px.x(), 0.05);
    EXPECT_NEAR(r.landmark_right->radius_px, p.truth->landmark_right.radius_px, 0.2);
  }
}

TEST(ImageHeight, RenderedHeadImagesGiveTheirHeight) {
  const FramePair p = W().Vergence(1.65);
  const ImageHeightResult r =
      VergenceHeightFromImages(p.left, p.right, W().vergence, *p.measured, W().servo.encoder(),
                               W().config.hsv, p.truth->X_WB.rotation());
  ASSERT_TRUE(r.valid) << r.reason;
  EXPECT_EQ(r.system, "vergence");
  EXPECT_LT(std::abs(r.h_m - p.truth->height_m), std::max(0.005, 4 * r.sigma_m));
  EXPECT_FALSE(r.disparity_px);
}

// A pair our renderer did not make: OpenCV draws a textured floor (blurred Gaussian noise) and an
// anti-aliased red disk at a sub-pixel centre, the right image is the same plane shifted by a
// known disparity d (cv::warpAffine, bilinear), and both go through JPEG at a webcam's quality.
// The rig is level and rectified, so the height is f b / d.
cv::Mat EncodeDecodeJpeg(const cv::Mat& image, int quality) {
  std::vector<unsigned char> bytes;
  cv::imencode(".jpg", image, bytes, {cv::IMWRITE_JPEG_QUALITY, quality});
  return cv::imdecode(bytes, cv::IMREAD_COLOR);
}

TEST(ImageHeight, APairDrawnByOpenCvGivesFbOverD) {
  const StereoRig& rig = W().stereo;
  cv::Mat noise(560, 800, CV_32FC1);
  cv::RNG rng(7);
  rng.fill(noise, cv::RNG::NORMAL, 0.0, 1.0);
  cv::GaussianBlur(noise, noise, cv::Size(0, 0), 2.0);
  cv::Mat grey;
  cv::normalize(noise, grey, 60, 190, cv::NORM_MINMAX, CV_8UC1);
  cv::Mat floor;
  cv::cvtColor(grey, floor, cv::COLOR_GRAY2BGR);
  for (double d : {22.37, 55.61}) {
    const double radius_px = rig.camera.fx_px * 0.10 * d / (rig.camera.fx_px * rig.baseline_m);  // r f / Z
    const cv::Point2d centre(rig.camera.cx_px + 0.3 * d, rig.camera.cy_px - 7.25);  // left image
    auto draw = [&](double shift) {
      // The floor plane at the landmark's depth moves by the same disparity as the disk.
      cv::Mat m = (cv::Mat_<double>(2, 3) << 1, 0, -80 - shift, 0, 1, -40);
      cv::Mat image;
      cv::warpAffine(floor, image, m, cv::Size(rig.camera.width_px, rig.camera.height_px), cv::INTER_LINEAR);
      constexpr int kShift = 8;  // sub-pixel bits of cv::circle
      const cv::Point c(static_cast<int>(std::lround((centre.x - shift) * (1 << kShift))),
                        static_cast<int>(std::lround(centre.y * (1 << kShift))));
      cv::circle(image, c, static_cast<int>(std::lround(radius_px * (1 << kShift))), cv::Scalar(40, 30, 200), cv::FILLED,
                 cv::LINE_AA, kShift);
      return EncodeDecodeJpeg(image, 80);
    };
    const cv::Mat left = draw(0.0), right = draw(d);
    const ImageHeightResult r =
        StereoHeightFromImages(left, right, rig, nullptr, W().config.hsv, Eigen::Matrix3d::Identity());
    ASSERT_TRUE(r.valid) << r.reason;
    const double h_true = rig.camera.fx_px * rig.baseline_m / d;
    ASSERT_TRUE(r.disparity_px);
    // Measured: 0.05 px of disparity off at 22 px (0.22 % of the height), 0.02 px at 56 px; on
    // our renderer's images the stereo estimate is within 0.01 px. The reported sigma is about
    // half of these errors here: an open point for the realistic-rig work.
    EXPECT_NEAR(*r.disparity_px, d, 0.06) << "d " << d;
    EXPECT_NEAR(r.h_m, h_true, 0.003 * h_true) << "d " << d;
    std::printf("OpenCV-drawn JPEG pair: d %.2f px -> h %.4f m (true %.4f m, sigma %.4f m)\n", d, r.h_m, h_true, r.sigma_m);
  }
}

TEST(ImageHeight, AMissingLandmarkOrAWrongSizeIsInvalidWithAReason) {
  const FramePair p = W().Stereo(1.65);
  const FramePair away = W().Stereo(1.65, 3.0);  // the landmark far out of view
  const ImageHeightResult r = StereoHeightFromImages(p.left, away.right, W().stereo, nullptr, W().config.hsv,
                                                     Eigen::Matrix3d::Identity());
  EXPECT_FALSE(r.valid);
  EXPECT_NE(r.reason.find("right"), std::string::npos) << r.reason;
  EXPECT_TRUE(r.landmark_left.has_value());
  EXPECT_FALSE(r.landmark_right.has_value());
  EXPECT_EQ(r.h_m, 0.0);
  cv::Mat small;
  cv::resize(p.right, small, cv::Size(320, 240));
  cv::Mat small_l;
  cv::resize(p.left, small_l, cv::Size(320, 240));
  const ImageHeightResult s = StereoHeightFromImages(small_l, small, W().stereo, nullptr, W().config.hsv,
                                                     Eigen::Matrix3d::Identity());
  EXPECT_FALSE(s.valid);
  EXPECT_NE(s.reason.find("640x480"), std::string::npos) << s.reason;
  const ImageHeightResult d = StereoHeightFromImages(p.left, small, W().stereo, nullptr, W().config.hsv,
                                                     Eigen::Matrix3d::Identity());
  EXPECT_FALSE(d.valid);
  EXPECT_NE(d.reason.find("differ in size"), std::string::npos) << d.reason;
  const nlohmann::json j = nlohmann::json::parse(ImageHeightToJson(r));
  EXPECT_FALSE(j["valid"].get<bool>());
  EXPECT_TRUE(j["h_m"].is_null());
  EXPECT_TRUE(j["landmark_right"].is_null());
  EXPECT_EQ(j["reason"].get<std::string>(), r.reason);
}

TEST(ImageHeight, JsonAndCsvCarryTheExactNumbers) {
  const FramePair p = W().Stereo(3.0);
  const ImageHeightResult r = StereoHeightFromImages(p.left, p.right, W().stereo, nullptr, W().config.hsv,
                                                     Eigen::Matrix3d::Identity());
  ASSERT_TRUE(r.valid) << r.reason;
  const nlohmann::json j = nlohmann::json::parse(ImageHeightToJson(r));
  EXPECT_EQ(j["system"], "stereo");
  EXPECT_EQ(j["h_m"].get<double>(), r.h_m);
  EXPECT_EQ(j["sigma_m"].get<double>(), r.sigma_m);
  EXPECT_EQ(j["disparity_px"].get<double>(), *r.disparity_px);
  EXPECT_EQ(j["landmark_left"][2].get<double>(), r.landmark_left->radius_px);
  EXPECT_TRUE(j["reason"].is_null());
  const std::string row = ImageHeightToCsvRow("a,b.png", "c.png", r);
  EXPECT_EQ(row.rfind("\"a,b.png\",c.png,stereo,1," + ShortestDecimal(r.h_m) + ",", 0), 0u) << row;
  const std::string header = ImageHeightCsvHeader();
  EXPECT_EQ(std::count(header.begin(), header.end(), ','), 13);
  EXPECT_EQ(std::count(row.begin(), row.end(), ','), 14);  // one more inside the quoted name
}

#ifdef QS_CLI
// The command returns exactly what the in-process estimator returns on the same files.
std::string RunCli(const std::string& args) {
  const std::string cmd = std::string(QS_CLI) + " " + args + " 2>/dev/null";
  FILE* f = popen(cmd.c_str(), "r");
  std::string out;
  char buf[4096];
  while (f && std::fgets(buf, sizeof buf, f)) out += buf;
  if (f) pclose(f);
  return out;
}

TEST(ImageHeight, TheCliReturnsExactlyTheInProcessResult) {
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / "qs_image_height_test";
  std::filesystem::create_directories(dir);
  for (double h : {0.8, 2.5}) {
    const FramePair p = W().Stereo(h);
    const std::string l = (dir / "l.png").string(), r = (dir / "r.png").string();
    ASSERT_TRUE(cv::imwrite(l, p.left) && cv::imwrite(r, p.right));
    const ImageHeightResult in = StereoHeightFromImages(cv::imread(l), cv::imread(r), W().stereo, nullptr,
                                                        W().config.hsv, Eigen::Matrix3d::Identity());
    ASSERT_TRUE(in.valid) << in.reason;
    const nlohmann::json j = nlohmann::json::parse(RunCli("height --json " + l + " " + r));
    EXPECT_EQ(j["h_m"].get<double>(), in.h_m) << "h " << h;
    EXPECT_EQ(j["sigma_m"].get<double>(), in.sigma_m);
    EXPECT_EQ(j["disparity_px"].get<double>(), *in.disparity_px);
    EXPECT_EQ(j["landmark_left"][0].get<double>(), in.landmark_left->cx_px);
  }
  const FramePair v = W().Vergence(2.0);
  const std::string l = (dir / "h1.png").string(), r = (dir / "h2.png").string();
  ASSERT_TRUE(cv::imwrite(l, v.left) && cv::imwrite(r, v.right));
  const HeadAngles& m = *v.measured;
  const ImageHeightResult in =
      VergenceHeightFromImages(cv::imread(l), cv::imread(r), W().vergence, m, W().servo.encoder(),
                               W().config.hsv, Eigen::Matrix3d::Identity());
  ASSERT_TRUE(in.valid) << in.reason;
  const std::string angles = ShortestDecimal(m.head1.pan_rad) + "," + ShortestDecimal(m.head2.pan_rad) + "," +
                             ShortestDecimal(m.head2.tilt_rad) + "," + ShortestDecimal(m.head1.tilt_rad);
  const nlohmann::json j = nlohmann::json::parse(RunCli("height --rig vergence --json --angles " + angles + " " + l + " " + r));
  EXPECT_EQ(j["system"], "vergence");
  EXPECT_EQ(j["h_m"].get<double>(), in.h_m);
  EXPECT_EQ(j["sigma_m"].get<double>(), in.sigma_m);
  std::filesystem::remove_all(dir);
}
#endif

}  // namespace
}  // namespace qs
