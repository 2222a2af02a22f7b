// Stereo calibration on real files and images from ../shared/data (MANIFEST.md): one fisheye rig
// in OpenCV and ROS formats, a ROS camera_info, OpenCV's intrinsics-only sample, and OpenCV's 13
// chessboard pairs (9x6 inner corners). The board's square size is not in the data; the tests use
// 0.025 m (OpenCV's left_intrinsics.yml, made from these images, records square_size 0.025), so
// the chessboard baseline is in those units.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/persistence.hpp>
#include <opencv2/imgcodecs.hpp>
#include <string>
#include <vector>

#include "core/io/calibration.h"

namespace qs {
namespace {

std::string Data(const std::string& relative) {
  return std::string(QS_DATA_DIR) + "/" + relative;
}

const std::string kFisheyeRig = "calibration/ros_image_pipeline_fisheye_stereo/";

TEST(CalibrationData, OpenCvStereoFileOfTheFisheyeRig) {
  const StereoCalibration c = LoadOpenCvStereoCalibration(Data(kFisheyeRig + "cam_stereo.yml"));
  EXPECT_NEAR(c.baseline_m(), 0.11705, 1e-4);
  EXPECT_NEAR(c.p_CrCl.x(), -0.11703102538044161, 1e-15);
  EXPECT_EQ(c.left.fx_px, 2.8688726950603882e+02);
  EXPECT_EQ(c.right.cy_px, 2.7039299202312253e+02);
  // Four coefficients and no model key: fisheye, and the calibration says how it was decided.
  EXPECT_EQ(c.distortion_model, DistortionModel::kEquidistant);
  EXPECT_EQ(c.left_fisheye.k1, -2.3670549365179198e-02);
  EXPECT_EQ(c.right_fisheye.k4, -1.6389276670477719e-03);
  EXPECT_TRUE(c.left.distortion.IsZero());
  EXPECT_NE(c.distortion_model_note.find("fisheye"), std::string::npos) << c.distortion_model_note;
  EXPECT_FALSE(c.has_image_size());  // the file has no image size
  ASSERT_TRUE(c.rectification);
  // The file's Q is cv::stereoRectify's; DisparityToDepthMatrix rebuilds it from P1 and P2.
  const Eigen::Matrix4d Q = DisparityToDepthMatrix(c.rectification->P1, c.rectification->P2);
  EXPECT_LT((Q - c.rectification->Q).cwiseAbs().maxCoeff(), 1e-9) << Q << "\n"
                                                                  << c.rectification->Q;
  EXPECT_NEAR(1.0 / c.rectification->Q(3, 2), c.baseline_m(), 1e-6);
  // The rectified rig needs an image size, which this file does not give.
  EXPECT_THROW(RectifiedStereoRig(c), std::invalid_argument);
}

TEST(CalibrationData, RosPairOfTheFisheyeRig) {
  const StereoCalibration c =
      LoadRosStereoCalibration(Data(kFisheyeRig + "left.yaml"), Data(kFisheyeRig + "right.yaml"));
  EXPECT_NEAR(c.baseline_m(), 0.11704, 1e-4);
  EXPECT_NEAR(c.baseline_m(), 11.405056 / 97.442957, 1e-12);
  EXPECT_EQ(c.left.width_px, 800);
  EXPECT_EQ(c.left.height_px, 503);
  EXPECT_EQ(c.left.fx_px, 290.738946);
  // The files say plumb_bob but carry four coefficients: read as fisheye, and said so.
  EXPECT_EQ(c.distortion_model, DistortionModel::kEquidistant);
  EXPECT_EQ(c.left_fisheye.k1, -0.054041);
  EXPECT_EQ(c.right_fisheye.k4, -0.003120);
  EXPECT_NE(c.distortion_model_note.find("plumb_bob"), std::string::npos)
      << c.distortion_model_note;
  EXPECT_NE(c.distortion_model_note.find("left.yaml"), std::string::npos)
      << c.distortion_model_note;
  // The right camera is to the right of the left one, as in the OpenCV file of the same rig.
  const StereoCalibration o = LoadOpenCvStereoCalibration(Data(kFisheyeRig + "cam_stereo.yml"));
  EXPECT_LT(c.p_CrCl.x(), -0.99 * c.baseline_m());
  EXPECT_NEAR(c.baseline_m(), o.baseline_m(), 1e-4);
  ASSERT_TRUE(c.rectification);
  EXPECT_EQ(c.rectification->P2(0, 3), -11.405056);
  EXPECT_NEAR(c.rectification->Q(3, 2), 1.0 / c.baseline_m(), 1e-9);
  // Its rectified principal point lies outside the image (cx = -65.9 px): a wide fisheye
  // rectified to a narrower, shifted view. Legal, and kept.
  const StereoRig rig = RectifiedStereoRig(c);
  EXPECT_EQ(rig.camera.cx_px, -65.870115);
  EXPECT_NEAR(rig.baseline_m, 11.405056 / 97.442957, 1e-12);
  // The maps build with the fisheye model, and rectify an image of the rig's size.
  const StereoRectifier rectifier(c);
  const RectifiedPair out = rectifier.Rectify(cv::Mat(503, 800, CV_8U, cv::Scalar(200)),
                                              cv::Mat(503, 800, CV_8U, cv::Scalar(200)));
  EXPECT_EQ(out.left.size(), cv::Size(800, 503));
}

TEST(CalibrationData, RosCameraInfoIsOneCamerasIntrinsics) {
  const RosCameraInfo info =
      LoadRosCameraInfo(Data("calibration/ros_image_common/test_calibration.yaml"));
  EXPECT_EQ(info.camera_name, "08144361026320a0");
  EXPECT_EQ(info.intrinsics.width_px, 640);
  EXPECT_EQ(info.intrinsics.height_px, 480);
  EXPECT_EQ(info.intrinsics.fx_px, 1168.68);
  EXPECT_EQ(info.intrinsics.fy_px, 1169.01);
  EXPECT_EQ(info.intrinsics.cx_px, 295.015);
  EXPECT_EQ(info.intrinsics.cy_px, 252.247);
  EXPECT_EQ(info.distortion_model, DistortionModel::kPlumbBob);
  EXPECT_TRUE(info.distortion_model_note.empty());
  EXPECT_EQ(info.intrinsics.distortion.k1, -1.04482);
  EXPECT_EQ(info.intrinsics.distortion.p2, 0.0287906);
  EXPECT_EQ(info.rectification, Eigen::Matrix3d::Identity());
  EXPECT_EQ(info.projection(1, 1), 1169.01);
  EXPECT_EQ(info.projection(0, 3), 0.0);
}

TEST(CalibrationData, IntrinsicsOnlyFileIsRejectedAloneAndLoadsWithExtrinsics) {
  const std::string intrinsics = Data("calibration/opencv_samples/intrinsics.yml");
  try {
    LoadOpenCvStereoCalibration(intrinsics);
    ADD_FAILURE() << "accepted a file without R and T";
  } catch (const CalibrationError& e) {
    EXPECT_EQ(e.source(), intrinsics);
    EXPECT_EQ(e.field(), "R");
    EXPECT_NE(std::string(e.what()).find("intrinsics only"), std::string::npos) << e.what();
  }
  // With the extrinsics file OpenCV's stereo_calib writes beside it.
  const std::string extrinsics = ::testing::TempDir() + "qs_calibration_data_extrinsics.yml";
  {
    cv::FileStorage fs(extrinsics, cv::FileStorage::WRITE);
    fs << "R" << cv::Mat(cv::Matx33d::eye()) << "T" << cv::Mat(cv::Vec3d(-0.0833, 0.001, 0.0003));
  }
  const StereoCalibration c = LoadOpenCvStereoCalibration(intrinsics, extrinsics);
  EXPECT_EQ(c.left.fx_px, 5.3480326845051309e+02);
  EXPECT_EQ(c.right.cx_px, 3.3455744527912015e+02);
  EXPECT_EQ(c.left.distortion.k2, -1.0354662043042675e+00);
  EXPECT_EQ(c.distortion_model, DistortionModel::kPlumbBob);
  EXPECT_NEAR(c.baseline_m(), 0.0833066, 1e-6);
  EXPECT_FALSE(c.has_image_size());
}

std::vector<std::pair<cv::Mat, cv::Mat>> ChessboardPairs() {
  std::vector<std::pair<cv::Mat, cv::Mat>> pairs;
  for (const char* n :
       {"01", "02", "03", "04", "05", "06", "07", "08", "09", "11", "12", "13", "14"}) {
    const std::string dir = Data("stereo/opencv_chessboard_pairs/");
    pairs.emplace_back(cv::imread(dir + "left" + n + ".jpg", cv::IMREAD_GRAYSCALE),
                       cv::imread(dir + "right" + n + ".jpg", cv::IMREAD_GRAYSCALE));
    EXPECT_FALSE(pairs.back().first.empty() || pairs.back().second.empty()) << n;
  }
  return pairs;
}

TEST(CalibrationData, ChessboardPairsCalibrateAndRectify) {
  const auto pairs = ChessboardPairs();
  const StereoCalibrationResult r = CalibrateStereoFromChessboards(pairs, cv::Size(9, 6), 0.025);
  std::printf(
      "chessboard: %d of %zu pairs, stereo RMS %.4f px (left %.4f, right %.4f), epipolar mean %.4f "
      "max %.4f px, "
      "baseline %.5f m\n",
      r.pairs_used, pairs.size(), r.rms_reprojection_error_px, r.left_rms_px, r.right_rms_px,
      r.epipolar_error_mean_px, r.epipolar_error_max_px, r.calibration.baseline_m());
  EXPECT_GE(r.pairs_used, 10);
  EXPECT_EQ(static_cast<int>(std::count(r.pair_used.begin(), r.pair_used.end(), true)),
            r.pairs_used);
  EXPECT_LT(r.rms_reprojection_error_px, 1.0);
  EXPECT_GT(r.rms_reprojection_error_px, 0.0);
  EXPECT_LT(r.epipolar_error_mean_px, 1.0);
  EXPECT_LT(r.epipolar_error_max_px, 1.0);
  const StereoCalibration& c = r.calibration;
  EXPECT_EQ(c.left.width_px, 640);
  EXPECT_EQ(c.rms_reprojection_error_px.value_or(-1), r.rms_reprojection_error_px);
  ASSERT_TRUE(c.rectification);
  // The same images gave OpenCV's sample fx = 535.9 px (with a fixed aspect ratio).
  EXPECT_NEAR(c.left.fx_px, 535.9, 0.02 * 535.9);
  EXPECT_LT(c.p_CrCl.x(), 0.0);  // the right camera is on the right

  const StereoRig rig = RectifiedStereoRig(c);
  EXPECT_GT(rig.camera.fx_px, 0.0);
  EXPECT_GT(rig.baseline_m, 0.0);
  EXPECT_NEAR(rig.baseline_m, c.baseline_m(), 1e-9);

  // The maps put the board's corners of a pair on the same rows.
  const StereoRectifier rectifier(c);
  const RectifiedPair rect = rectifier.Rectify(pairs[0].first, pairs[0].second);
  std::vector<cv::Point2f> cl, cr;
  ASSERT_TRUE(cv::findChessboardCorners(rect.left, cv::Size(9, 6), cl));
  ASSERT_TRUE(cv::findChessboardCorners(rect.right, cv::Size(9, 6), cr));
  if ((cl.back() - cl.front()).dot(cr.back() - cr.front()) < 0) std::reverse(cr.begin(), cr.end());
  double mean_dy = 0;
  for (std::size_t i = 0; i < cl.size(); ++i)
    mean_dy += std::abs(cl[i].y - cr[i].y) / static_cast<double>(cl.size());
  EXPECT_LT(mean_dy, 1.0);

  // Written and read back, it is the same calibration.
  const std::string path = ::testing::TempDir() + "qs_calibration_data_chessboard.yml";
  SaveOpenCvStereoCalibration(c, path);
  const StereoCalibration d = LoadOpenCvStereoCalibration(path);
  EXPECT_EQ(d.left.K(), c.left.K());
  EXPECT_EQ(d.right.distortion.ToOpenCv(), c.right.distortion.ToOpenCv());
  EXPECT_EQ(d.p_CrCl, c.p_CrCl);
  EXPECT_EQ(d.rectification->P2, c.rectification->P2);
}

TEST(CalibrationData, ChessboardPairsWithTheBoardMissingAreSkipped) {
  auto pairs = ChessboardPairs();
  pairs.resize(5);
  pairs[1].second = cv::Mat(480, 640, CV_8U, cv::Scalar(90));  // no board in one right image
  const StereoCalibrationResult r = CalibrateStereoFromChessboards(pairs, cv::Size(9, 6), 0.025);
  EXPECT_EQ(r.pairs_used, 4);
  EXPECT_EQ(r.pair_used, (std::vector<bool>{true, false, true, true, true}));
}

// Issue 19: `calibrate` on pairs whose left and right are swapped wrote a file that `height`
// then failed on with "internal error"; the calibration itself now refuses it and says why.
TEST(CalibrationData, SwappedChessboardPairsAreRefusedWithWhatToDo) {
  auto pairs = ChessboardPairs();
  pairs.resize(6);
  for (auto& p : pairs) std::swap(p.first, p.second);
  try {
    CalibrateStereoFromChessboards(pairs, cv::Size(9, 6), 0.025);
    FAIL() << "accepted a swapped rig";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("left and right are swapped"), std::string::npos) << e.what();
  }
}

TEST(CalibrationData, RepeatedViewsCountOnceAndTooFewDistinctAreRefused) {
  const auto all = ChessboardPairs();
  std::vector<std::pair<cv::Mat, cv::Mat>> copies(5, all[0]);
  try {
    CalibrateStereoFromChessboards(copies, cv::Size(9, 6), 0.025);
    FAIL() << "accepted five copies of one pair";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("got 1 of 5 (4 more repeat an earlier view"), std::string::npos)
        << e.what();
  }
  std::vector<std::pair<cv::Mat, cv::Mat>> mixed = {all[0], all[1], all[0], all[2], all[1], all[3]};
  const StereoCalibrationResult r = CalibrateStereoFromChessboards(mixed, cv::Size(9, 6), 0.025);
  EXPECT_EQ(r.pairs_used, 4);
  EXPECT_EQ(r.duplicates, 2);
  EXPECT_EQ(r.duplicate_of, (std::vector<int>{-1, -1, 0, -1, 1, -1}));
}

TEST(CalibrationData, QualityGateRefusesPairsOfDifferentMoments) {
  const auto pairs = ChessboardPairs();
  const StereoCalibrationResult good = CalibrateStereoFromChessboards(pairs, cv::Size(9, 6), 0.025);
  EXPECT_EQ(CalibrationQualityProblem(good), "");
  // Each left image with the right image of another pair: views that cannot be one rig.
  std::vector<std::pair<cv::Mat, cv::Mat>> shuffled;
  for (std::size_t i = 0; i < pairs.size(); ++i)
    shuffled.emplace_back(pairs[i].first, pairs[(i + 2) % pairs.size()].second);
  std::string problem;
  try {
    problem = CalibrationQualityProblem(CalibrateStereoFromChessboards(shuffled, cv::Size(9, 6), 0.025));
  } catch (const std::invalid_argument& e) {
    problem = e.what();  // the sanity gate may refuse it first (a rig that is no rig)
  }
  std::printf("shuffled pairs: %s\n", problem.c_str());
  EXPECT_FALSE(problem.empty());
  // The thresholds themselves, on the numbers of the issue's report.
  StereoCalibrationResult bad = good;
  bad.epipolar_error_max_px = 4600.0;
  EXPECT_NE(CalibrationQualityProblem(bad).find("epipolar error up to 4600 px, expected at most 2 px"),
            std::string::npos)
      << CalibrationQualityProblem(bad);
  bad = good;
  bad.rms_reprojection_error_px = 3.25;
  EXPECT_NE(CalibrationQualityProblem(bad).find("rms reprojection error 3.25 px, expected at most 1 px"),
            std::string::npos)
      << CalibrationQualityProblem(bad);
}

}  // namespace
}  // namespace qs
