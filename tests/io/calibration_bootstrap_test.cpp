// The calibration's uncertainty (chessboard_calibration.h, BootstrapStereoCalibration) on the real
// 13 chessboard pairs of OpenCV's samples in ../shared/data (9x6 inner corners, 0.025 m squares
// as in calibration_data_test.cpp), and its place in the OpenCV calibration file (key
// `uncertainty`, calibration_opencv.h).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <opencv2/core/persistence.hpp>
#include <opencv2/imgcodecs.hpp>
#include <string>
#include <vector>

#include "core/io/calibration.h"

namespace qs {
namespace {

constexpr double kDeg = M_PI / 180.0;

std::string Data(const std::string& relative) { return std::string(QS_DATA_DIR) + "/" + relative; }

const StereoCalibrationResult& Chessboard() {
  static const StereoCalibrationResult r = [] {
    std::vector<std::pair<cv::Mat, cv::Mat>> pairs;
    for (const char* n : {"01", "02", "03", "04", "05", "06", "07", "08", "09", "11", "12", "13", "14"}) {
      const std::string dir = Data("stereo/opencv_chessboard_pairs/");
      pairs.emplace_back(cv::imread(dir + "left" + n + ".jpg", cv::IMREAD_GRAYSCALE),
                         cv::imread(dir + "right" + n + ".jpg", cv::IMREAD_GRAYSCALE));
    }
    return CalibrateStereoFromChessboards(pairs, cv::Size(9, 6), 0.025);
  }();
  return r;
}

TEST(CalibrationBootstrap, RealChessboardPairsGiveSigmasOfTheExpectedOrderDeterministically) {
  const StereoCalibrationResult& r = Chessboard();
  ASSERT_EQ(r.left_corners.size(), static_cast<std::size_t>(r.pairs_used));
  CalibrationBootstrapOptions o;
  o.rounds = 25;
  o.seed = 7;
  const CalibrationBootstrap a = BootstrapStereoCalibration(r, o);
  const StereoCalibrationUncertainty& u = a.uncertainty;
  std::printf(
      "bootstrap, %d rounds (%d failed), %.2f s: focal %.3f %%, baseline %.3f %%, principal point %.3f px, "
      "rotation x %.4f deg, y %.4f deg, z %.4f deg; disparity offset at infinity %.3f px\n",
      a.rounds, a.failed_rounds, a.seconds, 100 * u.focal_rel, 100 * u.baseline_rel, u.principal_px,
      u.rotation_rad.x() / kDeg, u.rotation_rad.y() / kDeg, u.rotation_rad.z() / kDeg, a.disparity_offset_px);
  EXPECT_GT(a.disparity_offset_px, 0.0);
  // About y_S the written rotation is the rectified residual: the disparity offset over f.
  const double f = 0.5 * (r.calibration.left.fx_px + r.calibration.right.fx_px);
  EXPECT_NEAR(f * u.rotation_rad.y(), a.disparity_offset_px, 0.01 * a.disparity_offset_px);
  EXPECT_GE(a.rounds, 23);
  EXPECT_GE(u.focal_rel, 0.0005);
  EXPECT_LE(u.focal_rel, 0.02);
  EXPECT_GE(u.baseline_rel, 0.0005);
  EXPECT_LE(u.baseline_rel, 0.02);
  EXPECT_GT(u.principal_px, 0.05);
  EXPECT_LT(u.principal_px, 20.0);
  for (int i = 0; i < 3; ++i) {
    EXPECT_GE(u.rotation_rad[i], 0.005 * kDeg) << i;
    EXPECT_LE(u.rotation_rad[i], 0.5 * kDeg) << i;
  }
  EXPECT_NO_THROW(u.Validate());

  // The same seed, the same numbers; another seed, others (fewer rounds: the test's time).
  o.rounds = 8;
  const CalibrationBootstrap a8 = BootstrapStereoCalibration(r, o);
  const StereoCalibrationUncertainty& u8 = a8.uncertainty;
  const CalibrationBootstrap b = BootstrapStereoCalibration(r, o);
  EXPECT_EQ(b.uncertainty.focal_rel, u8.focal_rel);
  EXPECT_EQ(b.uncertainty.baseline_rel, u8.baseline_rel);
  EXPECT_EQ(b.uncertainty.principal_px, u8.principal_px);
  EXPECT_EQ(b.uncertainty.rotation_rad, u8.rotation_rad);
  o.seed = 8;
  const CalibrationBootstrap c = BootstrapStereoCalibration(r, o);
  EXPECT_NE(c.uncertainty.focal_rel, u8.focal_rel);
  // ... of the same order: a bootstrap's spread, not a draw's accident.
  EXPECT_NEAR(c.uncertainty.focal_rel / u.focal_rel, 1.0, 0.7);
  EXPECT_NEAR(c.uncertainty.rotation_rad.y() / u.rotation_rad.y(), 1.0, 0.7);

  o.rounds = 1;
  EXPECT_THROW(BootstrapStereoCalibration(r, o), std::invalid_argument);
  StereoCalibrationResult no_views = r;
  no_views.left_corners.clear();
  no_views.right_corners.clear();
  EXPECT_THROW(BootstrapStereoCalibration(no_views, {}), std::invalid_argument);
}

StereoCalibration WithUncertainty() {
  StereoCalibration c = Chessboard().calibration;
  c.uncertainty.focal_rel = 0.0026;
  c.uncertainty.baseline_rel = 0.0028;
  c.uncertainty.principal_px = 0.7;
  c.uncertainty.rotation_rad = Eigen::Vector3d(0.21, 0.11, 0.015) * kDeg;
  return c;
}

TEST(CalibrationBootstrap, FileRoundTripKeepsTheUncertaintyAndOpenCvStillReadsIt) {
  const StereoCalibration c = WithUncertainty();
  for (const char* ext : {".yml", ".xml", ".json"}) {
    const std::string path = ::testing::TempDir() + "qs_calibration_uncertainty" + ext;
    SaveOpenCvStereoCalibration(c, path);
    const StereoCalibration back = LoadOpenCvStereoCalibration(path);
    EXPECT_EQ(back.uncertainty.focal_rel, c.uncertainty.focal_rel) << ext;
    EXPECT_EQ(back.uncertainty.baseline_rel, c.uncertainty.baseline_rel) << ext;
    EXPECT_EQ(back.uncertainty.principal_px, c.uncertainty.principal_px) << ext;
    EXPECT_EQ(back.uncertainty.rotation_rad, c.uncertainty.rotation_rad) << ext;
    // OpenCV's own reading, as its stereo_calib sample does it: the extra key is in the way of nothing.
    cv::FileStorage fs(path, cv::FileStorage::READ);
    ASSERT_TRUE(fs.isOpened());
    cv::Mat K1, T;
    fs["K1"] >> K1;
    fs["T"] >> T;
    EXPECT_EQ(K1.at<double>(0, 0), c.left.fx_px);
    EXPECT_EQ(T.at<double>(0), c.p_CrCl.x());
    EXPECT_EQ(static_cast<double>(fs["uncertainty"]["rotation_y_rad"]), c.uncertainty.rotation_rad.y());
  }
  // Without it: unknown, all zero.
  StereoCalibration none = c;
  none.uncertainty = {};
  const std::string path = ::testing::TempDir() + "qs_calibration_no_uncertainty.yml";
  SaveOpenCvStereoCalibration(none, path);
  {
    std::ifstream in(path);
    const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    EXPECT_EQ(text.find("uncertainty"), std::string::npos);
  }
  const StereoCalibration back = LoadOpenCvStereoCalibration(path);
  EXPECT_FALSE(back.uncertainty.known());
  // A ROS pair carries none.
  const std::string ros = "calibration/ros_image_pipeline_fisheye_stereo/";
  EXPECT_FALSE(LoadRosStereoCalibration(Data(ros + "left.yaml"), Data(ros + "right.yaml")).uncertainty.known());
}

std::string Replace(std::string text, const std::string& from, const std::string& to) {
  const std::size_t at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) text.replace(at, from.size(), to);
  return text;
}

TEST(CalibrationBootstrap, BadSigmaInTheFileIsRefusedNamingTheKey) {
  const std::string path = ::testing::TempDir() + "qs_calibration_uncertainty_bad.yml";
  SaveOpenCvStereoCalibration(WithUncertainty(), path);
  std::ifstream in(path);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  // The line "   focal_rel: 2.6000000000000003e-03" (whatever digits): replace its value.
  auto with_value = [&](const std::string& key, const std::string& value) {
    const std::size_t at = text.find(key + ":");
    EXPECT_NE(at, std::string::npos) << key;
    const std::size_t end = text.find('\n', at);
    std::string t = text;
    t.replace(at, end - at, key + ": " + value);
    return t;
  };
  const struct {
    const char* key;
    const char* value;
  } cases[] = {{"focal_rel", "-1.0e-03"}, {"rotation_y_rad", ".nan"}, {"principal_px", "\"big\""},
               {"baseline_rel", "0.9"}};
  for (const auto& c : cases) {
    try {
      ParseOpenCvStereoCalibration(with_value(c.key, c.value), "bad.yml");
      ADD_FAILURE() << c.key << " = " << c.value << " was accepted";
    } catch (const CalibrationError& e) {
      const std::string what = e.what();
      EXPECT_EQ(e.field(), std::string("uncertainty.") + c.key) << what;
      EXPECT_NE(what.find("bad.yml"), std::string::npos) << what;
      EXPECT_EQ(what.find('\n'), std::string::npos) << what;
    }
  }
  // A field left out of the mapping is an error too (the mapping says it knows them all).
  const std::string missing = Replace(text, "principal_px", "principal_pixel");
  EXPECT_THROW(ParseOpenCvStereoCalibration(missing, "bad.yml"), CalibrationError);
}

}  // namespace
}  // namespace qs
