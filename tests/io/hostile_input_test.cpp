// Hostile input to the io readers (issue 19): PFM headers and data, Middlebury's calib.txt, the
// image list of `height --list`, OpenCV and ROS calibrations read from bytes, and the sanity gate
// every calibration passes (StereoCalibration::Validate): each case a clean one-line error.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <fstream>
#include <functional>
#include <string>

#include "core/base/input_error.h"
#include "core/geometry/rotation.h"
#include "core/io/calibration_opencv.h"
#include "core/io/calibration_ros.h"
#include "core/io/image_list.h"
#include "core/io/middlebury.h"
#include "core/io/pfm.h"

namespace qs {
namespace {

template <class E>
std::string ErrorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const E& e) {
    const std::string what = e.what();
    EXPECT_EQ(what.find('\n'), std::string::npos) << what;
    return what;
  } catch (const std::exception& e) {
    return std::string("wrong exception type: ") + e.what();
  }
  return "no error";
}

#define EXPECT_CONTAINS(text, words) \
  EXPECT_NE(std::string(text).find(words), std::string::npos) << (text)

std::string Pfm(const std::string& header, std::size_t floats) {
  return header + std::string(floats * 4, '\0');
}

TEST(HostilePfm, HeaderSizesAndScalesAreCheckedBeforeAllocating) {
  auto err = [](const std::string& bytes) {
    return ErrorOf<PfmError>([&] { ParsePfm(bytes, "d.pfm"); });
  };
  EXPECT_NO_THROW(ParsePfm(Pfm("Pf\n3 2\n-1\n", 6), "d.pfm"));
  EXPECT_CONTAINS(err(Pfm("Pf\n0 2\n-1\n", 0)), "at least 1 px");
  EXPECT_CONTAINS(err(Pfm("Pf\n-3 2\n-1\n", 6)), "at least 1 px");
  EXPECT_CONTAINS(err("Pf\n1000000 1000000\n-1\n"), "at most 33554432 pixels");
  EXPECT_CONTAINS(err("Pf\n40000 1\n-1\n"), "32768 px a side");
  EXPECT_CONTAINS(err("Pf\n99999999999999999999 1\n-1\n"), "malformed header");
  EXPECT_CONTAINS(err(Pfm("Pf\n3 2\n0\n", 6)), "non-zero finite scale");
  EXPECT_CONTAINS(err(Pfm("Pf\n3 2\nnan\n", 6)), "malformed header");
  EXPECT_CONTAINS(err(Pfm("Pf\n3 2\ninf\n", 6)), "malformed header");
  EXPECT_CONTAINS(err(Pfm("Pf\n03 2\n-1\n", 6)), "malformed header");
  EXPECT_CONTAINS(err(Pfm("Pf\n3 2\n-1\n", 5)), "truncated: expected 24 bytes");
  EXPECT_CONTAINS(err(Pfm("Pf\n3 2\n-1\n", 7)), "4 bytes after the last row");
  EXPECT_CONTAINS(err("PF\n1 1\n-1\n"), "colour PFM");
  EXPECT_CONTAINS(err(""), "not a PFM file");
  EXPECT_EQ(ErrorOf<PfmError>([] { ReadPfm("/dev/zero"); }).rfind("PFM /dev/zero: ", 0), 0u);
}

const char* kCalib =
    "cam0=[ 935 0 148 ; 0 935 138 ; 0 0 1 ] \n"
    "cam1=[ 935 0 198 ; 0 935 138 ; 0 0 1 ]\n"
    " doffs= 50 \n"
    "baseline= 160\n"
    " width= 347 \n"
    "height= 277 \n"
    "ndisp= 64\n"
    " isint= 0\n";

TEST(HostileMiddlebury, CalibTxtIsStrictAndSane) {
  const MiddleburyCalib c = ParseMiddleburyCalib(kCalib, "calib.txt");
  EXPECT_EQ(c.ndisp, 64);
  EXPECT_EQ(c.width_px, 347);
  EXPECT_EQ(c.baseline_mm, 160.0);
  EXPECT_EQ(c.cam1[2], 198.0);
  auto err = [](const std::string& text) {
    return ErrorOf<MiddleburyError>([&] { ParseMiddleburyCalib(text, "calib.txt"); });
  };
  auto replace = [](std::string s, const std::string& from, const std::string& to) {
    return s.replace(s.find(from), from.size(), to);
  };
  const std::string base = kCalib;
  EXPECT_CONTAINS(err(replace(base, "ndisp= 64", "ndisp= 064")), "calib.txt:7: ndisp: expected an integer");
  EXPECT_CONTAINS(err(replace(base, "ndisp= 64", "ndisp= 0")), "ndisp: expected an integer in [1, 10000]");
  EXPECT_CONTAINS(err(replace(base, "ndisp= 64\n", "")), "ndisp: missing");
  EXPECT_CONTAINS(err(base + "ndisp=32\n"), "calib.txt:9: ndisp: duplicate key (first at line 7)");
  EXPECT_CONTAINS(err(replace(base, "baseline= 160", "baseline= -160")), "baseline > 0");
  EXPECT_CONTAINS(err(replace(base, "baseline= 160", "baseline= nan")), "baseline: expected a decimal");
  EXPECT_CONTAINS(err(replace(base, "width= 347", "width= 0")), "width: expected an integer in [1");
  EXPECT_CONTAINS(err(replace(base, "[ 935 0 148", "[ -935 0 148")), "cam0: expected");
  EXPECT_CONTAINS(err(replace(base, " ; 0 0 1 ]\n", " ]\n")), "cam1: expected");
  EXPECT_CONTAINS(err(replace(base, "doffs= 50", "doffs= 5")), "doffs: expected cam1's cx - cam0's cx (50 px)");
  EXPECT_CONTAINS(err(base + "focal=3\n"), "focal: unknown key");
  EXPECT_CONTAINS(err(base + "no equals sign\n"), "calib.txt:9: expected 'key=value'");
}

TEST(HostileImageList, StrictFieldsWithLineNumbers) {
  const ImageList ok = ParseImageList("left,right\n\na.png,b.png\r\n c.png , d.png\n", "l.csv");
  ASSERT_EQ(ok.rows.size(), 2u);
  EXPECT_EQ(ok.rows[1].line, 4);
  EXPECT_EQ(ok.rows[1].left, "c.png");
  const ImageList v = ParseImageList("left,right,a1,a2,a3,a4\nl,r,0.1,0.2,0.05,\nl,r,0.1,0.2,0.05,0.04\n", "v.csv");
  EXPECT_EQ(v.rows[0].angles_rad.size(), 3u);
  EXPECT_EQ(v.rows[1].angles_rad.size(), 4u);
  auto err = [](const std::string& text) {
    return ErrorOf<InputError>([&] { ParseImageList(text, "l.csv"); });
  };
  EXPECT_CONTAINS(err(""), "l.csv: expected a header");
  EXPECT_CONTAINS(err("left,right\n"), "at least one row");
  EXPECT_CONTAINS(err("left,rihgt\na,b\n"), "l.csv:1: expected a header of columns left,right");
  EXPECT_CONTAINS(err("left,right,left\na,b,c\n"), "l.csv:1: left: expected each column once");
  EXPECT_CONTAINS(err("left,right\na,b,c\n"), "l.csv:2: expected 2 fields as in the header, got 3");
  EXPECT_CONTAINS(err("left,right\na\n"), "l.csv:2: expected 2 fields");
  EXPECT_CONTAINS(err("left,right\n,b\n"), "l.csv:2: left: expected the path");
  EXPECT_CONTAINS(err("left,right,a1,a2,a3\na,b,0.1,x,0\n"), "l.csv:2: a2: expected a joint angle");
  EXPECT_CONTAINS(err("left,right,a1,a2,a3\na,b,0.1,nan,0\n"), "a2: expected a joint angle");
  EXPECT_CONTAINS(err("left,right,a1,a2,a3\na,b,0.1,7,0\n"), "[-pi, pi]");
  EXPECT_CONTAINS(err("left,right,a1\na,b,0.1\n"), "all of a1,a2,a3");
  EXPECT_CONTAINS(err(std::string("left,right\na\0b,c\n", 17)), "l.csv:2: expected text, got a control character");
  EXPECT_EQ(ErrorOf<InputError>([] { ReadImageList("/dev/zero"); }).rfind("image list /dev/zero: ", 0), 0u);
}

StereoCalibration Rig() {
  StereoCalibration c;
  c.left = CameraIntrinsics::FromFov(640, 480, 60.0);
  c.right = CameraIntrinsics::FromFov(640, 480, 60.0);
  c.R_CrCl = Eigen::Matrix3d::Identity();
  c.p_CrCl = Eigen::Vector3d(-0.12, 0.001, 0.0);
  return c;
}

TEST(HostileCalibration, TheSanityGateRefusesASwappedOrVerticalRig) {
  EXPECT_NO_THROW(Rig().Validate());
  StereoCalibration swapped = Rig();
  swapped.p_CrCl.x() = 0.12;  // the baseline's sign flipped: the right camera on the left
  std::string what;
  try {
    swapped.Validate();
  } catch (const std::invalid_argument& e) {
    what = e.what();
  }
  EXPECT_CONTAINS(what, "p_CrCl: expected the right camera on the right");
  EXPECT_CONTAINS(what, "swap");
  StereoCalibration vertical = Rig();
  vertical.p_CrCl = Eigen::Vector3d(0.0, -0.12, 0.0);
  what.clear();
  try {
    vertical.Validate();
  } catch (const std::invalid_argument& e) {
    what = e.what();
  }
  EXPECT_CONTAINS(what, "a horizontal rig");
  EXPECT_CONTAINS(what, "side by side");
  StereoCalibration wild = Rig();
  wild.left.distortion.k1 = 5000;
  EXPECT_THROW(wild.Validate(), std::invalid_argument);
  StereoCalibration squashed = Rig();
  squashed.left.fy_px = squashed.left.fx_px / 10;
  EXPECT_THROW(squashed.Validate(), std::invalid_argument);
}

TEST(HostileCalibration, OpenCvFilesWithAFlippedBaselineAreRefusedByTheLoader) {
  const std::string path = ::testing::TempDir() + "/hostile_good.yml";
  SaveOpenCvStereoCalibration(Rig(), path);
  std::ifstream in(path);
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_NO_THROW(ParseOpenCvStereoCalibration(text, path));
  const std::size_t t = text.find("-1.2");
  ASSERT_NE(t, std::string::npos) << text;
  std::string flipped = text;
  flipped.erase(t, 1);  // T.x = +0.12
  EXPECT_CONTAINS(ErrorOf<CalibrationError>([&] { ParseOpenCvStereoCalibration(flipped, "f.yml"); }),
                  "f.yml: T: expected the right camera on the right");
}

TEST(HostileCalibration, OpenCvBytesNeverLetACvExceptionOut) {
  for (const std::string& text :
       {std::string(""), std::string("\0\0\0", 3), std::string("%YAML:1.0\nK1: !!opencv-matrix\n  rows: 3\n"),
        std::string("<?xml version=\"1.0\"?><opencv_storage><K1 type_id=\"opencv-matrix\"><rows>-3"),
        std::string("{\"K1\": [1, 2"), std::string("%YAML:1.0\nK1: [1, 2, 3, 4, 5, 6, 7, 8, 9]\nK1: []\n"),
        std::string("%YAML:1.0\n") + std::string(5000, '['),
        // Found by fuzz_calibration_opencv: "rows: <" made OpenCV allocate 48 GB; a line of four
        // dashes and more made its YAML parser loop for ever, and so did a tag that starts a
        // line (the document's root tagged), after "---" or on a line of its own, and a mapping
        // whose block structure breaks (these stop at the strict YAML check), and a root that
        // YAML reads as a multi-line scalar (stops at the mapping check).
        std::string("%YAML:1.0\nK1: !!opencv-matrix\n   rows: <\n   cols: 3\n   dt: d\n   data: [ 1 ]\n"),
        std::string("%YAML:1.0\n----a:1.0\n----b\n   a:1, 0. ]"), std::string("%YAML:1.\n--- !. -.\nP --\n\n"),
        std::string("%YAML:1.\n---\n!. -.\nP --\n\n"), std::string("%YAML:1.\n   d: d\n -0 --\nK1"),
        std::string("%YAML:1.\n a:P\n0 --\n\x1a"), std::string("%YAML:1.\n a:P\n0 --\n")}) {
    const std::string what = ErrorOf<CalibrationError>([&] { ParseOpenCvStereoCalibration(text, "c.yml"); });
    EXPECT_EQ(what.rfind("c.yml", 0), 0u) << what;
    EXPECT_EQ(what.find("OpenCV(4"), std::string::npos) << what;
  }
  EXPECT_EQ(ErrorOf<CalibrationError>([] { LoadOpenCvStereoCalibration("/dev/zero"); })
                .rfind("calibration /dev/zero: ", 0),
            0u);
}

TEST(HostileCalibration, RosNumbersFollowTheOneGrammar) {
  const std::string good =
      "image_width: 640\nimage_height: 480\ncamera_matrix:\n  rows: 3\n  cols: 3\n"
      "  data: [500, 0, 320, 0, 500, 240, 0, 0, 1]\ndistortion_model: plumb_bob\n"
      "distortion_coefficients:\n  rows: 1\n  cols: 5\n  data: [0, 0, 0, 0, 0]\n"
      "rectification_matrix:\n  rows: 3\n  cols: 3\n  data: [1, 0, 0, 0, 1, 0, 0, 0, 1]\n"
      "projection_matrix:\n  rows: 3\n  cols: 4\n  data: [500, 0, 320, 0, 0, 500, 240, 0, 0, 0, 1, 0]\n";
  EXPECT_NO_THROW(ParseRosCameraInfo(good, "l.yaml"));
  auto err = [&](const std::string& from, const std::string& to) {
    std::string s = good;
    s.replace(s.find(from), from.size(), to);
    return ErrorOf<CalibrationError>([&] { ParseRosCameraInfo(s, "l.yaml"); });
  };
  EXPECT_CONTAINS(err("image_width: 640", "image_width: 01200"), "l.yaml: image_width: expected an image size");
  EXPECT_CONTAINS(err("[500, 0, 320,", "[0x1f4, 0, 320,"), "camera_matrix.data: expected a decimal number");
  EXPECT_CONTAINS(err("[500, 0, 320,", "[.inf, 0, 320,"), "camera_matrix.data: expected a decimal number");
  EXPECT_CONTAINS(err("image_height: 480", "image_height: 480\nimage_height: 240"), "duplicate key");
  EXPECT_CONTAINS(err("image_height: 480", "? [a]\n: 1"), "complex key");
}

}  // namespace
}  // namespace qs
