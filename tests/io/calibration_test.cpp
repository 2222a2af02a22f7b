// Stereo calibration without third-party data: the value type's checks, the writer/loader round
// trip, clear errors for broken files, the ROS R/T derivation and rectification against OpenCV on
// a synthetic rig.
#include "core/io/calibration.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <functional>
#include <limits>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#include <string>

#include "core/geometry/rotation.h"

namespace qs {
namespace {

std::string TempPath(const std::string& name) {
  return ::testing::TempDir() + "qs_calibration_" + name;
}

std::string WriteFile(const std::string& name, const std::string& text) {
  const std::string path = TempPath(name);
  std::ofstream(path, std::ios::binary | std::ios::trunc) << text;
  return path;
}

// A plausible 640x480 rig: 12 cm baseline, a small rotation, mild distortion.
StereoCalibration SyntheticCalibration() {
  StereoCalibration c;
  c.left = CameraIntrinsics::FromFov(640, 480, 60.0);
  c.left.cx_px = 322.25;
  c.left.cy_px = 236.5;
  c.left.distortion = {-0.21, 0.05, 1e-3, -5e-4, 0.0};
  c.right = CameraIntrinsics::FromFov(640, 480, 61.0);
  c.right.fy_px = c.right.fx_px * 1.001;
  c.right.distortion = {-0.19, 0.03, -7e-4, 2e-4, 0.01};
  c.R_CrCl = RotationFromEulerZyx({0.01, -0.02, 0.005});
  c.p_CrCl = Eigen::Vector3d(-0.12, 0.002, -0.001);
  return c;
}

std::string ErrorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const CalibrationError& e) {
    return e.what();
  } catch (const std::exception& e) {
    return std::string("wrong exception type: ") + e.what();
  }
  return "no error";
}

template <class F>
std::string InvalidArgumentOf(F f) {
  try {
    f();
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "no error";
}

void ExpectCalibrationError(const std::string& path, const std::string& field,
                            const std::string& words) {
  try {
    LoadOpenCvStereoCalibration(path);
    ADD_FAILURE() << "accepted " << path;
  } catch (const CalibrationError& e) {
    const std::string what = e.what();
    EXPECT_EQ(e.source(), path) << what;
    EXPECT_EQ(e.field(), field) << what;
    EXPECT_NE(what.find(words), std::string::npos) << what;
    EXPECT_EQ(what.rfind(path + ": " + field + ": ", 0), 0u) << what;
    EXPECT_EQ(what.find('\n'), std::string::npos) << "not one line: " << what;
  }
}

const char* kGoodHeader =
    "%YAML:1.0\n"
    "K1: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n   data: [ 500., 0., 320., 0., 500., "
    "240., 0., 0., 1. ]\n"
    "D1: !!opencv-matrix\n   rows: 1\n   cols: 5\n   dt: d\n   data: [ -0.2, 0.05, 0., 0., 0. ]\n"
    "K2: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n   data: [ 505., 0., 318., 0., 505., "
    "242., 0., 0., 1. ]\n"
    "D2: [ -0.21, 0.04, 0., 0., 0. ]\n";
const char* kGoodExtrinsics =
    "R: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n   data: [ 1., 0., 0., 0., 1., 0., 0., "
    "0., 1. ]\n"
    "T: [ -0.1, 0., 0. ]\n";

TEST(StereoCalibration, DefaultIsTheNominalRigAndValid) {
  const StereoCalibration c;
  c.Validate();
  EXPECT_DOUBLE_EQ(c.baseline_m(), 0.15);
  EXPECT_TRUE(c.has_image_size());
  EXPECT_EQ(c.distortion_model, DistortionModel::kPlumbBob);
  EXPECT_TRUE(c.X_CrCl().IsNearlyEqualTo(RigidTransform(Eigen::Vector3d(-0.15, 0, 0)), 1e-15));
}

TEST(StereoCalibration, ValidateNamesTheField) {
  auto expect = [](const std::function<void(StereoCalibration&)>& edit, const std::string& field) {
    StereoCalibration c = SyntheticCalibration();
    edit(c);
    const std::string what = InvalidArgumentOf([&] { c.Validate(); });
    EXPECT_EQ(what.rfind(field + ": expected", 0), 0u) << field << " -> " << what;
  };
  expect([](StereoCalibration& c) { c.left.fx_px = std::nan(""); }, "left.fx_px");
  expect([](StereoCalibration& c) { c.right.cx_px = 1300; }, "right.cx_px");
  expect([](StereoCalibration& c) { c.right.width_px = 800; }, "right.width_px");
  expect([](StereoCalibration& c) { c.R_CrCl(0, 1) += 0.01; }, "R_CrCl");
  expect([](StereoCalibration& c) { c.R_CrCl = -c.R_CrCl; }, "R_CrCl");
  expect([](StereoCalibration& c) { c.p_CrCl.setZero(); }, "p_CrCl");
  expect([](StereoCalibration& c) { c.p_CrCl = Eigen::Vector3d(-120, 0, 0); }, "p_CrCl");  // mm
  expect([](StereoCalibration& c) { c.distortion_model = DistortionModel::kEquidistant; },
         "left.distortion");
  expect([](StereoCalibration& c) { c.left_fisheye.k3 = std::numeric_limits<double>::infinity(); },
         "left_fisheye");
  expect([](StereoCalibration& c) { c.rms_reprojection_error_px = -1.0; },
         "rms_reprojection_error_px");
  expect(
      [](StereoCalibration& c) {
        c.rectification = ComputeStereoRectification(c);
        c.rectification->P2(0, 3) *= 1.01;  // baseline no longer |T|
      },
      "rectification.P2");
  expect(
      [](StereoCalibration& c) {
        c.rectification = ComputeStereoRectification(c);
        c.rectification->R1(2, 2) = 0.5;
      },
      "rectification.R1");
}

TEST(StereoCalibration, UnknownImageSizeIsValidWithoutThePrincipalPointBound) {
  StereoCalibration c = SyntheticCalibration();
  c.left.width_px = c.left.height_px = c.right.width_px = c.right.height_px = 0;
  EXPECT_FALSE(c.has_image_size());
  c.Validate();
  c.left.fy_px = 0;
  EXPECT_EQ(InvalidArgumentOf([&] { c.Validate(); }).rfind("left.fy_px: expected", 0), 0u);
}

TEST(CalibrationError, IsOneLineSourceFieldMessage) {
  const CalibrationError e("cam.yml", "K1", "expected a 3x3 matrix, got 2x3");
  EXPECT_STREQ(e.what(), "cam.yml: K1: expected a 3x3 matrix, got 2x3");
  EXPECT_EQ(e.field(), "K1");
  EXPECT_STREQ(CalibrationError("", "", "x\ny").what(), "x y");
}

TEST(OpenCvCalibrationFile, RoundTripIsExactInEveryFormat) {
  StereoCalibration c = SyntheticCalibration();
  c.rectification = ComputeStereoRectification(c);
  c.rms_reprojection_error_px = 0.1 / 3.0;
  for (const char* ext : {".yml", ".yaml", ".xml", ".json"}) {
    const std::string path = TempPath(std::string("roundtrip") + ext);
    SaveOpenCvStereoCalibration(c, path);
    const StereoCalibration d = LoadOpenCvStereoCalibration(path);
    EXPECT_EQ(d.left.width_px, 640) << ext;
    EXPECT_EQ(d.right.height_px, 480) << ext;
    EXPECT_EQ(d.left.K(), c.left.K()) << ext;
    EXPECT_EQ(d.right.K(), c.right.K()) << ext;
    EXPECT_EQ(d.left.distortion.ToOpenCv(), c.left.distortion.ToOpenCv()) << ext;
    EXPECT_EQ(d.right.distortion.ToOpenCv(), c.right.distortion.ToOpenCv()) << ext;
    EXPECT_EQ(d.distortion_model, DistortionModel::kPlumbBob) << ext;
    EXPECT_TRUE(d.distortion_model_note.empty()) << d.distortion_model_note;
    EXPECT_EQ(d.R_CrCl, c.R_CrCl) << ext;
    EXPECT_EQ(d.p_CrCl, c.p_CrCl) << ext;
    ASSERT_TRUE(d.rectification) << ext;
    EXPECT_EQ(d.rectification->R1, c.rectification->R1) << ext;
    EXPECT_EQ(d.rectification->R2, c.rectification->R2) << ext;
    EXPECT_EQ(d.rectification->P1, c.rectification->P1) << ext;
    EXPECT_EQ(d.rectification->P2, c.rectification->P2) << ext;
    EXPECT_EQ(d.rectification->Q, c.rectification->Q) << ext;
    ASSERT_TRUE(d.rms_reprojection_error_px) << ext;
    EXPECT_EQ(*d.rms_reprojection_error_px, *c.rms_reprojection_error_px) << ext;

    // cv::FileStorage reads the file as OpenCV's own stereo files.
    cv::FileStorage fs(path, cv::FileStorage::READ);
    ASSERT_TRUE(fs.isOpened()) << ext;
    cv::Mat K1, T;
    fs["K1"] >> K1;
    fs["T"] >> T;
    EXPECT_EQ(K1.at<double>(0, 0), c.left.fx_px) << ext;
    EXPECT_EQ(T.at<double>(0), c.p_CrCl.x()) << ext;
    EXPECT_EQ(static_cast<int>(fs["image_width"]), 640) << ext;
  }
}

TEST(OpenCvCalibrationFile, FisheyeAndUnknownSizeRoundTrip) {
  StereoCalibration c = SyntheticCalibration();
  c.left.distortion = c.right.distortion = {};
  c.distortion_model = DistortionModel::kEquidistant;
  c.left_fisheye = {-0.0237, -0.0281, 0.0134, -0.0029};
  c.right_fisheye = {-0.0457, -0.0080, 0.0052, -0.0016};
  c.left.width_px = c.left.height_px = c.right.width_px = c.right.height_px = 0;
  const std::string path = TempPath("fisheye.yml");
  SaveOpenCvStereoCalibration(c, path);
  const StereoCalibration d = LoadOpenCvStereoCalibration(path);
  EXPECT_EQ(d.distortion_model, DistortionModel::kEquidistant);
  EXPECT_TRUE(d.distortion_model_note.empty())
      << "the file names its model: " << d.distortion_model_note;
  EXPECT_EQ(d.left_fisheye.ToOpenCv(), c.left_fisheye.ToOpenCv());
  EXPECT_EQ(d.right_fisheye.ToOpenCv(), c.right_fisheye.ToOpenCv());
  EXPECT_TRUE(d.left.distortion.IsZero());
  EXPECT_FALSE(d.has_image_size());
  EXPECT_FALSE(d.rectification);
  EXPECT_FALSE(d.rms_reprojection_error_px);
}

TEST(OpenCvCalibrationFile, AcceptsOpenCvSampleSpellings) {
  // M1/M2, sequences, image_size, T as 1x3, a float matrix.
  const std::string path = WriteFile(
      "spellings.yml",
      "%YAML:1.0\n"
      "image_size: [ 640, 480 ]\n"
      "M1: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: f\n   data: [ 500., 0., 320., 0., 500., "
      "240., 0., 0., 1. ]\n"
      "D1: !!opencv-matrix\n   rows: 5\n   cols: 1\n   dt: d\n   data: [ -0.2, 0.05, 0., 0., 0. ]\n"
      "M2: [ 505., 0., 318., 0., 505., 242., 0., 0., 1. ]\n"
      "D2: !!opencv-matrix\n   rows: 1\n   cols: 8\n   dt: d\n   data: [ -0.21, 0.04, 0., 0., "
      "0.01, 0., 0., 0. ]\n"
      "R: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n   data: [ 1., 0., 0., 0., 1., 0., "
      "0., 0., 1. ]\n"
      "T: !!opencv-matrix\n   rows: 1\n   cols: 3\n   dt: d\n   data: [ -0.1, 0., 0. ]\n"
      "rms: 0.25\n");
  const StereoCalibration c = LoadOpenCvStereoCalibration(path);
  EXPECT_EQ(c.left.width_px, 640);
  EXPECT_EQ(c.left.height_px, 480);
  EXPECT_EQ(c.left.fx_px, 500.0);
  EXPECT_EQ(c.right.cy_px, 242.0);
  EXPECT_EQ(c.left.distortion.k2, 0.05);
  EXPECT_EQ(c.right.distortion.k3, 0.01);
  EXPECT_NEAR(c.baseline_m(), 0.1, 1e-15);
  EXPECT_EQ(c.rms_reprojection_error_px.value_or(-1), 0.25);

  const StereoCalibration w = LoadOpenCvStereoCalibration(WriteFile(
      "wh.yml", std::string(kGoodHeader) + kGoodExtrinsics + "width: 800\nheight: 600\n"));
  EXPECT_EQ(w.left.width_px, 800);
  EXPECT_EQ(w.right.height_px, 600);
  const StereoCalibration none = LoadOpenCvStereoCalibration(
      WriteFile("nosize.yml", std::string(kGoodHeader) + kGoodExtrinsics));
  EXPECT_FALSE(none.has_image_size());
  EXPECT_EQ(none.left.width_px, 0);
}

TEST(OpenCvCalibrationFile, FourCoefficientsAreReadAsFisheyeAndSaySo) {
  std::string text = std::string(kGoodHeader) + kGoodExtrinsics;
  text.replace(text.find("[ -0.2, 0.05, 0., 0., 0. ]"), std::strlen("[ -0.2, 0.05, 0., 0., 0. ]"),
               "[ -0.02, 0.01, 0.003, -0.001 ]");
  text.replace(text.find("cols: 5"), std::strlen("cols: 5"), "cols: 4");
  text.replace(text.find("[ -0.21, 0.04, 0., 0., 0. ]"), std::strlen("[ -0.21, 0.04, 0., 0., 0. ]"),
               "[ -0.03, 0.02, 0.001, 0.0 ]");
  const StereoCalibration c = LoadOpenCvStereoCalibration(WriteFile("four.yml", text));
  EXPECT_EQ(c.distortion_model, DistortionModel::kEquidistant);
  EXPECT_EQ(c.left_fisheye.k1, -0.02);
  EXPECT_EQ(c.left_fisheye.k4, -0.001);
  EXPECT_EQ(c.right_fisheye.k2, 0.02);
  EXPECT_TRUE(c.left.distortion.IsZero());
  EXPECT_NE(c.distortion_model_note.find("fisheye"), std::string::npos) << c.distortion_model_note;

  // A file that names plumb_bob for five coefficients is plain plumb bob; equidistant needs four.
  EXPECT_EQ(
      LoadOpenCvStereoCalibration(WriteFile("pb.yml", std::string(kGoodHeader) + kGoodExtrinsics +
                                                          "distortion_model: plumb_bob\n"))
          .distortion_model,
      DistortionModel::kPlumbBob);
  const std::string eq = WriteFile(
      "eq5.yml", std::string(kGoodHeader) + kGoodExtrinsics + "distortion_model: equidistant\n");
  ExpectCalibrationError(eq, "D1", "expected 4 coefficients");
}

TEST(OpenCvCalibrationFile, BrokenFilesGiveAClearError) {
  const std::string good = std::string(kGoodHeader) + kGoodExtrinsics;
  LoadOpenCvStereoCalibration(WriteFile("good.yml", good));  // the base case loads

  auto replaced = [&](const std::string& from, const std::string& to) {
    std::string s = good;
    const auto at = s.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    return s.replace(at, from.size(), to);
  };
  ExpectCalibrationError(WriteFile("nok1.yml", replaced("K1:", "KK:")), "K1",
                         "expected a 3x3 matrix, got nothing");
  ExpectCalibrationError(
      WriteFile(
          "k1_2x3.yml",
          replaced("rows: 3\n   cols: 3\n   dt: d\n   data: [ 500., 0., 320., 0., 500., 240., 0., "
                   "0., 1. ]",
                   "rows: 2\n   cols: 3\n   dt: d\n   data: [ 500., 0., 320., 0., 500., 240. ]")),
      "K1", "expected a 3x3 matrix, got 2x3");
  ExpectCalibrationError(WriteFile("k1_nan.yml", replaced("500., 0., 320.", "500., 0., .nan")),
                         "K1", "expected finite numbers, got nan at row 1, column 3");
  ExpectCalibrationError(WriteFile("k1_skew.yml", replaced("500., 0., 320.", "500., 3., 320.")),
                         "K1", "no skew");
  ExpectCalibrationError(
      WriteFile("k1_string.yml", replaced("K1: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n "
                                          "  data: [ 500., 0., 320., 0., 500., 240., 0., 0., 1. ]",
                                          "K1: \"a camera\"")),
      "K1", "expected a 3x3 matrix, got 'a camera'");
  ExpectCalibrationError(WriteFile("d2_text.yml", replaced("[ -0.21, 0.04,", "[ -0.21, abc,")),
                         "D2", "element 2 is");
  ExpectCalibrationError(
      WriteFile("d2_count.yml", replaced("[ -0.21, 0.04, 0., 0., 0. ]", "[ -0.21, 0.04, 0. ]")),
      "D2", "expected 5 coefficients k1 k2 p1 p2 k3 (plumb_bob) or 4");
  ExpectCalibrationError(
      WriteFile("d2_rational.yml", replaced("[ -0.21, 0.04, 0., 0., 0. ]",
                                            "[ -0.21, 0.04, 0., 0., 0., 0.3, 0., 0. ]")),
      "D2", "got coefficient 6 = 0.3");
  ExpectCalibrationError(
      WriteFile("t_nan.yml", replaced("T: [ -0.1, 0., 0. ]", "T: [ -0.1, .nan, 0. ]")), "T",
      "expected finite numbers");
  ExpectCalibrationError(WriteFile("t_2.yml", replaced("T: [ -0.1, 0., 0. ]", "T: [ -0.1, 0. ]")),
                         "T", "expected a 3x1 matrix, got a sequence of 2 numbers");
  ExpectCalibrationError(
      WriteFile("r_bad.yml", replaced("data: [ 1., 0., 0., 0., 1., 0., 0., 0., 1. ]",
                                      "data: [ 1., 0.1, 0., 0., 1., 0., 0., 0., 1. ]")),
      "R", "rotation");
  ExpectCalibrationError(
      WriteFile("t_mm.yml", replaced("T: [ -0.1, 0., 0. ]", "T: [ -100., 0., 0. ]")), "T",
      "millimetres");
  ExpectCalibrationError(WriteFile("width_only.yml", good + "image_width: 640\n"), "image_height",
                         "expected the image height");
  ExpectCalibrationError(
      WriteFile("width_text.yml", good + "image_width: wide\nimage_height: 480\n"), "image_width",
      "expected an image size in pixels");
  ExpectCalibrationError(
      WriteFile("half_rect.yml", good + "R1: [ 1., 0., 0., 0., 1., 0., 0., 0., 1. ]\n"), "R2",
      "all present or all absent");
  ExpectCalibrationError(WriteFile("model.yml", good + "distortion_model: kannala\n"),
                         "distortion_model", "got 'kannala'");

  // File-level failures name the file only.
  const std::string missing = TempPath("does_not_exist.yml");
  EXPECT_EQ(ErrorOf([&] { LoadOpenCvStereoCalibration(missing); }),
            "calibration " + missing + ": no such file");
  const std::string not_yaml = WriteFile("not_yaml.yml", "%YAML:1.0\nK1: [ 1, 2\n  : : }{\n");
  const std::string e1 = ErrorOf([&] { LoadOpenCvStereoCalibration(not_yaml); });
  EXPECT_EQ(e1.rfind(not_yaml + ": expected an OpenCV FileStorage file", 0), 0u) << e1;
  EXPECT_EQ(e1.find('\n'), std::string::npos) << e1;
  const std::string list = WriteFile("list.yml", "%YAML:1.0\n- 1\n- 2\n");
  const std::string e2 = ErrorOf([&] { LoadOpenCvStereoCalibration(list); });
  EXPECT_EQ(e2.rfind(list + ": ", 0), 0u) << e2;
  EXPECT_NE(e2.find("expected"), std::string::npos) << e2;
}

TEST(OpenCvCalibrationFile, IntrinsicsOnlyIsRejectedAloneAndLoadsWithItsExtrinsics) {
  const std::string intrinsics = WriteFile("intrinsics.yml", kGoodHeader);
  const std::string extrinsics =
      WriteFile("extrinsics.yml", std::string("%YAML:1.0\n") + kGoodExtrinsics);
  ExpectCalibrationError(intrinsics, "R", "intrinsics only");
  const StereoCalibration c = LoadOpenCvStereoCalibration(intrinsics, extrinsics);
  EXPECT_EQ(c.left.fx_px, 500.0);
  EXPECT_NEAR(c.baseline_m(), 0.1, 1e-15);
}

// ROS camera_info text for one camera of a rectified pair.
std::string RosYaml(const CameraIntrinsics& k, const Eigen::Matrix3d& R,
                    const Eigen::Matrix<double, 3, 4>& P, const std::string& model = "plumb_bob") {
  auto list = [](const double* v, int n) {
    std::string s = "[";
    for (int i = 0; i < n; ++i) {
      char buf[40];
      std::snprintf(buf, sizeof buf, "%.17g", v[i]);
      s += (i ? ", " : "") + std::string(buf);
    }
    return s + "]";
  };
  const Eigen::Matrix<double, 3, 3, Eigen::RowMajor> Kr = k.K(), Rr = R;
  const Eigen::Matrix<double, 3, 4, Eigen::RowMajor> Pr = P;
  const cv::Vec<double, 5> d = k.distortion.ToOpenCv();
  return "image_width: " + std::to_string(k.width_px) +
         "\nimage_height: " + std::to_string(k.height_px) +
         "\ncamera_name: test\ncamera_matrix:\n  rows: 3\n  cols: 3\n  data: " +
         list(Kr.data(), 9) + "\ndistortion_model: " + model +
         "\ndistortion_coefficients:\n  rows: 1\n  cols: 5\n  data: " + list(d.val, 5) +
         "\nrectification_matrix:\n  rows: 3\n  cols: 3\n  data: " + list(Rr.data(), 9) +
         "\nprojection_matrix:\n  rows: 3\n  cols: 4\n  data: " + list(Pr.data(), 12) + "\n";
}

TEST(RosCalibrationFiles, PairGivesBackTheRigThatMadeIt) {
  const StereoCalibration c = SyntheticCalibration();
  const StereoRectification rect = ComputeStereoRectification(c);
  const std::string left = WriteFile("ros_left.yaml", RosYaml(c.left, rect.R1, rect.P1));
  const std::string right = WriteFile("ros_right.yaml", RosYaml(c.right, rect.R2, rect.P2));
  const StereoCalibration d = LoadRosStereoCalibration(left, right);
  EXPECT_EQ(d.distortion_model, DistortionModel::kPlumbBob);
  EXPECT_TRUE(d.distortion_model_note.empty()) << d.distortion_model_note;
  EXPECT_EQ(d.left.K(), c.left.K());
  EXPECT_EQ(d.right.distortion.ToOpenCv(), c.right.distortion.ToOpenCv());
  EXPECT_LT((d.R_CrCl - c.R_CrCl).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_LT((d.p_CrCl - c.p_CrCl).cwiseAbs().maxCoeff(), 1e-12);
  ASSERT_TRUE(d.rectification);
  EXPECT_LT((d.rectification->Q - rect.Q).cwiseAbs().maxCoeff(),
            1e-9 * rect.Q.cwiseAbs().maxCoeff());
  EXPECT_EQ(d.rectification->P2, rect.P2);

  // The right file with the left's projection has no baseline; mismatched sizes are caught.
  EXPECT_NE(ErrorOf([&] { LoadRosStereoCalibration(left, left); }).find("expected a baseline term"),
            std::string::npos);
  CameraIntrinsics big = c.right;
  big.width_px = 800;
  big.cx_px = 399.5;
  const std::string right800 = WriteFile("ros_right800.yaml", RosYaml(big, rect.R2, rect.P2));
  EXPECT_EQ(ErrorOf([&] {
              LoadRosStereoCalibration(left, right800);
            }).rfind(right800 + ": image_width: expected the image size", 0),
            0u);
}

TEST(CalibrationDisparityToDepth, EqualsOpenCvsQForHorizontalAndVerticalRigs) {
  StereoCalibration c = SyntheticCalibration();
  for (int vertical = 0; vertical < 2; ++vertical) {
    StereoRectification r;
    if (vertical) {
      // The sanity gate refuses a vertical rig (StereoCalibration::Validate), so OpenCV is asked
      // directly: DisparityToDepthMatrix still serves the ROS loader before that gate.
      c.p_CrCl = Eigen::Vector3d(0.001, -0.11, 0.002);
      cv::Mat R1, R2, P1, P2, Q;
      cv::stereoRectify(cv::Mat(c.left.ToOpenCvK()), cv::Mat(c.left.distortion.ToOpenCv()),
                        cv::Mat(c.right.ToOpenCvK()), cv::Mat(c.right.distortion.ToOpenCv()),
                        cv::Size(640, 480), cv::Mat(c.R_CrCl.rows(), 3, CV_64F, c.R_CrCl.data()).t(),
                        cv::Mat(3, 1, CV_64F, c.p_CrCl.data()), R1, R2, P1, P2, Q,
                        cv::CALIB_ZERO_DISPARITY, -1.0);
      for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 4; ++j) {
          r.P1(i, j) = P1.at<double>(i, j);
          r.P2(i, j) = P2.at<double>(i, j);
        }
      for (int i = 0; i < 4; ++i)
        for (int j = 0; j < 4; ++j) r.Q(i, j) = Q.at<double>(i, j);
    } else {
      r = ComputeStereoRectification(c, -1.0);
    }
    const Eigen::Matrix4d Q = DisparityToDepthMatrix(r.P1, r.P2);
    EXPECT_LT((Q - r.Q).cwiseAbs().maxCoeff(), 1e-9 * r.Q.cwiseAbs().maxCoeff())
        << "vertical " << vertical << "\n"
        << Q << "\n"
        << r.Q;
  }
}

TEST(RosCalibrationFiles, BrokenFilesGiveAClearError) {
  const StereoCalibration c = SyntheticCalibration();
  const StereoRectification rect = ComputeStereoRectification(c);
  const std::string good = RosYaml(c.left, rect.R1, rect.P1);
  LoadRosCameraInfo(WriteFile("ros_good.yaml", good));
  auto expect = [&](const std::string& name, const std::string& text, const std::string& field,
                    const std::string& words) {
    const std::string path = WriteFile(name, text);
    try {
      LoadRosCameraInfo(path);
      ADD_FAILURE() << "accepted " << name;
    } catch (const CalibrationError& e) {
      EXPECT_EQ(e.source(), path);
      EXPECT_EQ(e.field(), field) << e.what();
      EXPECT_NE(std::string(e.what()).find(words), std::string::npos) << e.what();
      EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos) << e.what();
    }
  };
  auto replaced = [&](const std::string& from, const std::string& to) {
    std::string s = good;
    const auto at = s.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    return s.replace(at, from.size(), to);
  };
  expect("ros_nok.yaml", replaced("camera_matrix:", "camera_matrixx:"), "camera_matrix",
         "got nothing");
  expect("ros_k23.yaml", replaced("camera_matrix:\n  rows: 3", "camera_matrix:\n  rows: 2"),
         "camera_matrix", "expected {rows: 3, cols: 3, data: [9 numbers]}, got 2x3");
  expect("ros_kdata.yaml",
         replaced("camera_matrix:\n  rows: 3\n  cols: 3\n  data: [",
                  "camera_matrix:\n  rows: 3\n  cols: 3\n  data: [1, "),
         "camera_matrix.data", "expected 9 numbers");
  expect("ros_width.yaml", replaced("image_width: 640", "image_width: -3"), "image_width",
         "got '-3'");
  expect("ros_model.yaml", replaced("distortion_model: plumb_bob", "distortion_model: unified"),
         "distortion_model", "got 'unified'");
  expect("ros_fisheye5.yaml",
         replaced("distortion_model: plumb_bob", "distortion_model: equidistant"),
         "distortion_coefficients", "expected 4 coefficients");
  auto with_data = [&](const std::string& key, const std::string& list) {
    std::string s = good;
    const auto at = s.find("data: [", s.find(key + ":"));
    return s.replace(at, s.find(']', at) - at + 1, "data: " + list);
  };
  expect("ros_nan.yaml",
         with_data("projection_matrix", "[500, 0, 320, 0, 0, 500, 240, .nan, 0, 0, 1, 0]"),
         "projection_matrix.data", "expected a decimal number such as 640, -0.25 or 1.5e-3 (no leading zeros, hex, inf or nan), got '.nan' at element 8");
  expect("ros_rot.yaml", with_data("rectification_matrix", "[1, 0.5, 0, 0, 1, 0, 0, 0, 1]"),
         "rectification_matrix", "expected a rotation matrix");
  expect("ros_skew.yaml", with_data("camera_matrix", "[500, 2, 320, 0, 500, 240, 0, 0, 1]"),
         "camera_matrix", "no skew");
  expect("ros_cx.yaml", with_data("camera_matrix", "[500, 0, 1900, 0, 500, 240, 0, 0, 1]"),
         "camera_matrix", "cx_px: expected a principal point within one image size of the image");
  expect("ros_text.yaml", with_data("distortion_coefficients", "[0.1, x, 0, 0, 0]"),
         "distortion_coefficients.data", "got 'x' at element 2");
  expect("ros_list.yaml", "- 1\n- 2\n", "", "expected a ROS camera_info mapping");
  const std::string not_yaml =
      WriteFile("ros_not_yaml.yaml", "image_width: [640\ncamera_matrix: {{\n");
  const std::string e = ErrorOf([&] { LoadRosCameraInfo(not_yaml); });
  EXPECT_EQ(e.rfind(not_yaml + ": expected ROS camera_info YAML, got invalid YAML at line", 0), 0u)
      << e;
  const std::string missing = TempPath("ros_missing.yaml");
  EXPECT_EQ(ErrorOf([&] { LoadRosCameraInfo(missing); }), "calibration " + missing + ": no such file");
}

TEST(RosCalibrationFiles, DeclaredEquidistantLoadsAsFisheyeWithoutANote) {
  const StereoCalibration c = SyntheticCalibration();
  const StereoRectification rect = ComputeStereoRectification(c);
  std::string text = RosYaml(c.left, rect.R1, rect.P1, "equidistant");
  text.replace(text.find("cols: 5"), 7, "cols: 4");
  const auto data = text.find("data: [", text.find("distortion_coefficients:"));
  text.replace(data, text.find(']', data) - data + 1, "data: [0.1, -0.02, 0.003, -0.0004]");
  const RosCameraInfo info = LoadRosCameraInfo(WriteFile("ros_eq.yaml", text));
  EXPECT_EQ(info.distortion_model, DistortionModel::kEquidistant);
  EXPECT_TRUE(info.distortion_model_note.empty());
  EXPECT_EQ(info.fisheye.k4, -0.0004);
  EXPECT_TRUE(info.intrinsics.distortion.IsZero());
  EXPECT_EQ(info.camera_name, "test");
}

TEST(CalibrationRectification, RectifiedRigProjectsLikeP1AndP2) {
  StereoCalibration c = SyntheticCalibration();
  c.rectification = ComputeStereoRectification(c);
  const StereoRig rig = RectifiedStereoRig(c);
  const StereoRectification& r = *c.rectification;
  EXPECT_EQ(rig.camera.fx_px, r.P1(0, 0));
  EXPECT_TRUE(rig.camera.distortion.IsZero());
  EXPECT_NEAR(rig.baseline_m, c.baseline_m(), 1e-12);
  // A point 2 m ahead of the left camera, seen through the rectified cameras.
  const Eigen::Vector3d p_ClQ(0.3, -0.2, 2.0);
  const Eigen::Vector3d p_NlQ = r.R1 * p_ClQ;
  const Eigen::Vector3d ul = r.P1 * p_NlQ.homogeneous(), ur = r.P2 * p_NlQ.homogeneous();
  const Eigen::Vector3d p_SQ = p_NlQ - Eigen::Vector3d(0.5 * rig.baseline_m, 0, 0);
  const auto px = rig.Project(p_SQ);
  ASSERT_TRUE(px.left && px.right);
  EXPECT_LT((*px.left - ul.hnormalized()).norm(), 1e-9);
  EXPECT_LT((*px.right - ur.hnormalized()).norm(), 1e-9);
  EXPECT_NEAR(ul.hnormalized().y(), ur.hnormalized().y(), 1e-9);

  StereoCalibration swapped = c;
  swapped.rectification->P2(0, 3) = -swapped.rectification->P2(0, 3);
  EXPECT_NE(InvalidArgumentOf([&] { RectifiedStereoRig(swapped); }).find("rectification.P2"),
            std::string::npos);
  StereoCalibration none = SyntheticCalibration();
  EXPECT_EQ(
      InvalidArgumentOf([&] { RectifiedStereoRig(none); }).rfind("rectification: expected", 0), 0u);
}

TEST(CalibrationRectification, RectifierMovesADistortedSpotToItsRectifiedPixel) {
  StereoCalibration c = SyntheticCalibration();
  c.rectification = ComputeStereoRectification(c);
  const StereoRectifier rectifier(c);
  EXPECT_EQ(rectifier.image_size(), cv::Size(640, 480));
  const StereoRectification& r = *c.rectification;
  const Eigen::Vector3d p_ClQ(-0.5, 0.35, 2.0);  // well off-axis: distortion matters
  const Eigen::Vector3d p_CrQ = c.R_CrCl * p_ClQ + c.p_CrCl;
  auto spot = [](const CameraIntrinsics& k, const Eigen::Vector3d& p_CQ) {
    std::vector<cv::Point2d> px;
    cv::projectPoints(std::vector<cv::Point3d>{{p_CQ.x(), p_CQ.y(), p_CQ.z()}}, cv::Vec3d(),
                      cv::Vec3d(), cv::Mat(k.ToOpenCvK()), cv::Mat(k.distortion.ToOpenCv()), px);
    cv::Mat image(480, 640, CV_32F, cv::Scalar(0));
    for (int v = 0; v < 480; ++v)
      for (int u = 0; u < 640; ++u) {
        const double d2 = (u - px[0].x) * (u - px[0].x) + (v - px[0].y) * (v - px[0].y);
        image.at<float>(v, u) = static_cast<float>(std::exp(-d2 / (2 * 2.0 * 2.0)));
      }
    return image;
  };
  const RectifiedPair out = rectifier.Rectify(spot(c.left, p_ClQ), spot(c.right, p_CrQ));
  auto centroid = [](const cv::Mat& image) {
    const cv::Moments m = cv::moments(image);
    return Eigen::Vector2d(m.m10 / m.m00, m.m01 / m.m00);
  };
  const Eigen::Vector3d p_NlQ = r.R1 * p_ClQ;
  const Eigen::Vector2d expected_l = (r.P1 * p_NlQ.homogeneous()).hnormalized();
  const Eigen::Vector2d expected_r = (r.P2 * p_NlQ.homogeneous()).hnormalized();
  EXPECT_LT((centroid(out.left) - expected_l).norm(), 0.1);
  EXPECT_LT((centroid(out.right) - expected_r).norm(), 0.1);

  EXPECT_EQ(InvalidArgumentOf([&] {
              rectifier.Rectify(cv::Mat(10, 10, CV_8U), cv::Mat(480, 640, CV_8U));
            }).rfind("left: expected an image of the calibration's size 640x480, got 10x10", 0),
            0u);
  EXPECT_EQ(InvalidArgumentOf([&] {
              StereoRectifier{SyntheticCalibration()};
            }).rfind("rectification: expected", 0),
            0u);
}

TEST(CalibrationRectification, ComputeNeedsAPlumbBobRigOfKnownSize) {
  StereoCalibration fisheye = SyntheticCalibration();
  fisheye.left.distortion = fisheye.right.distortion = {};
  fisheye.distortion_model = DistortionModel::kEquidistant;
  EXPECT_EQ(InvalidArgumentOf([&] {
              ComputeStereoRectification(fisheye);
            }).rfind("distortion_model: expected", 0),
            0u);
  StereoCalibration unknown = SyntheticCalibration();
  unknown.left.width_px = unknown.left.height_px = unknown.right.width_px =
      unknown.right.height_px = 0;
  EXPECT_NE(InvalidArgumentOf([&] { ComputeStereoRectification(unknown); }).find("unknown"),
            std::string::npos);
  EXPECT_EQ(InvalidArgumentOf([&] {
              ComputeStereoRectification(SyntheticCalibration(), 2.0);
            }).rfind("alpha:", 0),
            0u);
}

TEST(ChessboardCalibration, RejectsBadArgumentsNamingTheField) {
  const cv::Mat grey(480, 640, CV_8U, cv::Scalar(128));
  const std::vector<std::pair<cv::Mat, cv::Mat>> three(3, {grey, grey});
  EXPECT_EQ(InvalidArgumentOf([&] {
              CalibrateStereoFromChessboards({}, {9, 6}, 0.025);
            }).rfind("pairs: expected", 0),
            0u);
  EXPECT_EQ(InvalidArgumentOf([&] {
              CalibrateStereoFromChessboards(three, {1, 6}, 0.025);
            }).rfind("inner_corners:", 0),
            0u);
  EXPECT_EQ(InvalidArgumentOf([&] {
              CalibrateStereoFromChessboards(three, {9, 6}, 0.0);
            }).rfind("square_m:", 0),
            0u);
  EXPECT_EQ(
      InvalidArgumentOf([&] {
        CalibrateStereoFromChessboards({{grey, cv::Mat(240, 320, CV_8U)}}, {9, 6}, 0.025);
      }).rfind("pairs[0].right: expected the size of the first image, 640x480, got 320x240", 0),
      0u);
  EXPECT_EQ(
      InvalidArgumentOf([&] {
        CalibrateStereoFromChessboards(three, {9, 6}, 0.025);
      }),
      "pairs: expected at least 3 distinct pairs in which both images show the whole 9x6 board, got 0 of 3");
}

}  // namespace
}  // namespace qs
