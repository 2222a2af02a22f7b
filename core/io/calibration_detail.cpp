#include "core/io/calibration_detail.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "core/base/number_format.h"

namespace qs::calibration_detail {

void Require(bool ok, const std::string& field, const std::string& expected) {
  if (!ok) throw std::invalid_argument(field + ": expected " + expected);
}

std::string Num(double x) { return ShortestDecimal(x); }

std::string OneLine(std::string s) {
  std::replace(s.begin(), s.end(), '\n', ' ');
  std::replace(s.begin(), s.end(), '\r', ' ');
  while (!s.empty() && s.back() == ' ') s.pop_back();
  return s;
}

std::string ShapeText(int rows, int cols) {
  return std::to_string(rows) + "x" + std::to_string(cols);
}

cv::Mat KMat(const CameraIntrinsics& k) {
  return cv::Mat(k.ToOpenCvK()).clone();
}

cv::Mat PlumbBobMat(const Distortion& d) {
  cv::Mat out(1, 5, CV_64F);
  const cv::Vec<double, 5> v = d.ToOpenCv();
  for (int i = 0; i < 5; ++i) out.at<double>(0, i) = v[i];
  return out;
}

cv::Mat FisheyeMat(const FisheyeDistortion& d) {
  cv::Mat out(1, 4, CV_64F);
  const cv::Vec4d v = d.ToOpenCv();
  for (int i = 0; i < 4; ++i) out.at<double>(0, i) = v[i];
  return out;
}

// declared: the file's distortion_model ("" when it names none).
Lens InterpretDistortion(const std::vector<double>& d, const std::string& declared,
                         const std::string& source, const std::string& field) {
  const int n = static_cast<int>(d.size());
  Lens lens;
  if (declared == "equidistant" || declared == "fisheye") {
    if (n != 4) {
      throw CalibrationError(
          source, field,
          "expected 4 coefficients k1 k2 k3 k4 for the declared fisheye model '" + declared +
              "', got " + std::to_string(n));
    }
    lens.model = DistortionModel::kEquidistant;
    lens.fisheye = {d[0], d[1], d[2], d[3]};
    return lens;
  }
  if (!declared.empty() && declared != "plumb_bob" && declared != "rational_polynomial") {
    throw CalibrationError(
        source, "distortion_model",
        "expected plumb_bob, rational_polynomial, equidistant or fisheye, got '" + declared + "'");
  }
  if (declared == "rational_polynomial" && n != 5 && n != 8 && n != 12 && n != 14) {
    throw CalibrationError(
        source, field,
        "expected 8 coefficients k1 k2 p1 p2 k3 k4 k5 k6 for rational_polynomial, got " +
            std::to_string(n));
  }
  if (n == 4) {
    lens.model = DistortionModel::kEquidistant;
    lens.fisheye = {d[0], d[1], d[2], d[3]};
    lens.inferred_fisheye = true;
    return lens;
  }
  if (n == 0) return lens;
  if (n == 5 || n == 8 || n == 12 || n == 14) {
    for (int i = 5; i < n; ++i) {
      if (d[static_cast<std::size_t>(i)] != 0.0) {
        throw CalibrationError(
            source, field,
            "expected k1 k2 p1 p2 k3 (further coefficients zero: the camera model "
            "has no rational, thin-prism or tilt terms), got coefficient " +
                std::to_string(i + 1) + " = " + Num(d[static_cast<std::size_t>(i)]));
      }
    }
    lens.plumb_bob = {d[0], d[1], d[2], d[3], d[4]};
    return lens;
  }
  throw CalibrationError(source, field,
                         "expected 5 coefficients k1 k2 p1 p2 k3 (plumb_bob) or 4 k1 k2 k3 k4 "
                         "(fisheye), got " +
                             std::to_string(n));
}

std::string FisheyeNote(const std::string& what, const std::string& declared) {
  if (declared.empty()) {
    return what +
           ": 4 distortion coefficients and no distortion_model: read as fisheye "
           "(equidistant) k1 k2 k3 k4, the model that writes four (cv::stereoCalibrate writes 5)";
  }
  return what + ": 4 distortion coefficients under distortion_model " + declared +
         ", which has 5 (k1 k2 t1 t2 k3): read as fisheye (equidistant) k1 k2 k3 k4, the model "
         "that "
         "writes four";
}

void RequireCameraMatrix(const Eigen::Matrix3d& K, const std::string& source,
                         const std::string& field) {
  const double scale = std::max(1.0, std::abs(K(0, 0)));
  const bool ok = std::abs(K(0, 1)) <= 1e-9 * scale && K(1, 0) == 0.0 && K(2, 0) == 0.0 &&
                  K(2, 1) == 0.0 && std::abs(K(2, 2) - 1.0) <= 1e-12;
  if (!ok) {
    std::ostringstream got;
    got << "[" << Num(K(0, 0)) << " " << Num(K(0, 1)) << " " << Num(K(0, 2)) << "; " << Num(K(1, 0))
        << " " << Num(K(1, 1)) << " " << Num(K(1, 2)) << "; " << Num(K(2, 0)) << " " << Num(K(2, 1))
        << " " << Num(K(2, 2)) << "]";
    throw CalibrationError(
        source, field,
        "expected a camera matrix [fx 0 cx; 0 fy cy; 0 0 1] (no skew), got " + got.str());
  }
}

CameraIntrinsics IntrinsicsFrom(const Eigen::Matrix3d& K, int width_px, int height_px) {
  CameraIntrinsics k;
  k.width_px = width_px;
  k.height_px = height_px;
  k.fx_px = K(0, 0);
  k.fy_px = K(1, 1);
  k.cx_px = K(0, 2);
  k.cy_px = K(1, 2);
  k.distortion = {};
  return k;
}

std::pair<std::string, std::string> SplitField(const std::string& what) {
  const auto colon = what.find(": ");
  if (colon == std::string::npos) return {"", what};
  return {what.substr(0, colon), what.substr(colon + 2)};
}

bool StartsWith(const std::string& s, const std::string& prefix) {
  return s.rfind(prefix, 0) == 0;
}

}  // namespace qs::calibration_detail
