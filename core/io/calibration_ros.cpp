#include "core/io/calibration_ros.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <fstream>
#include <initializer_list>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "core/base/file_read.h"
#include "core/base/strict_number.h"
#include "core/config/yaml_strict.h"
#include "core/geometry/rotation.h"
#include "core/io/calibration_detail.h"

namespace qs {

using calibration_detail::FisheyeNote;
using calibration_detail::InterpretDistortion;
using calibration_detail::IntrinsicsFrom;
using calibration_detail::kRotationTol;
using calibration_detail::Lens;
using calibration_detail::RequireCameraMatrix;
using calibration_detail::ShapeText;
using calibration_detail::SplitField;
using calibration_detail::StartsWith;

namespace {

std::string Describe(const YAML::Node& n) {
  switch (n.Type()) {
    case YAML::NodeType::Scalar:
      return "'" + n.Scalar() + "'";
    case YAML::NodeType::Sequence:
      return "a sequence of " + std::to_string(n.size());
    case YAML::NodeType::Map:
      return "a mapping";
    case YAML::NodeType::Null:
      return "nothing";
    default:
      return "nothing";
  }
}

std::string ReadYamlFile(const std::string& path) {
  try {
    return ReadInputFile(path, kMaxTextFileBytes, "calibration");
  } catch (const InputError& e) {
    throw CalibrationError("", "", e.what());
  }
}

YAML::Node ParseYaml(const std::string& text, const std::string& path) {
  try {
    return LoadStrictYaml(text);
  } catch (const YamlStrictError& e) {
    // "expected ROS camera_info YAML, got invalid YAML at line 2, column 14: <why>"
    const std::string where = e.line() > 0 ? " at line " + std::to_string(e.line()) + ", column " +
                                                 std::to_string(e.column())
                                           : std::string();
    const std::string prefix = "invalid YAML: ";
    const std::string& m = e.message();
    throw CalibrationError(path, e.field(),
                           "expected ROS camera_info YAML, got " +
                               (m.rfind(prefix, 0) == 0
                                    ? "invalid YAML" + where + ": " + m.substr(prefix.size())
                                    : "YAML it does not accept" + where + ": " + m));
  }
}

// A plain scalar in the one number grammar (base/strict_number.h).
std::optional<double> RosDecimal(const YAML::Node& n) {
  return ScalarIsPlain(n) ? ParseStrictDecimal(n.Scalar()) : std::nullopt;
}
std::optional<std::int64_t> RosInteger(const YAML::Node& n) {
  return ScalarIsPlain(n) ? ParseStrictInteger(n.Scalar()) : std::nullopt;
}

int RosSize(const YAML::Node& root, const std::string& source, const char* key) {
  const YAML::Node n = root[key];
  if (n) {
    const std::optional<std::int64_t> v = RosInteger(n);
    if (v && *v >= 1 && *v <= 65536) return static_cast<int>(*v);
  }
  throw CalibrationError(source, key,
                         "expected an image size in pixels, an integer in [1, 65536], got " +
                             (n ? Describe(n) : std::string("nothing")));
}

// {rows, cols, data} with rows and cols as given (cols < 0: any).
Eigen::MatrixXd RosMatrix(const YAML::Node& root, const std::string& source, const char* key,
                          int rows, int cols) {
  const std::string expected = cols < 0 ? "{rows: 1, cols: N, data: [N numbers]}"
                                        : "{rows: " + std::to_string(rows) +
                                              ", cols: " + std::to_string(cols) + ", data: [" +
                                              std::to_string(rows * cols) + " numbers]}";
  const YAML::Node n = root[key];
  if (!n || !n.IsMap()) {
    throw CalibrationError(
        source, key,
        "expected " + expected + ", got " + (n ? Describe(n) : std::string("nothing")));
  }
  auto dim = [&](const char* name) {
    const YAML::Node d = n[name];
    if (d) {
      const std::optional<std::int64_t> v = RosInteger(d);
      if (v && *v >= 0 && *v <= 64) return static_cast<int>(*v);
    }
    throw CalibrationError(
        source, std::string(key) + "." + name,
        "expected an integer in [0, 64], got " + (d ? Describe(d) : std::string("nothing")));
  };
  const int r = dim("rows"), c = dim("cols");
  if (r != rows || (cols >= 0 && c != cols) || c < 0) {
    throw CalibrationError(source, key, "expected " + expected + ", got " + ShapeText(r, c));
  }
  const YAML::Node data = n["data"];
  if (!data || !data.IsSequence() || static_cast<int>(data.size()) != r * c) {
    throw CalibrationError(source, std::string(key) + ".data",
                           "expected " + std::to_string(r * c) + " numbers (rows x cols), got " +
                               (data ? Describe(data) : std::string("nothing")));
  }
  Eigen::MatrixXd m(r, c);
  for (int i = 0; i < r * c; ++i) {
    const YAML::Node e = data[static_cast<std::size_t>(i)];
    const std::optional<double> v = RosDecimal(e);
    if (!v) {
      throw CalibrationError(source, std::string(key) + ".data",
                             std::string("expected ") + kDecimalGrammar + ", got " + Describe(e) +
                                 " at element " + std::to_string(i + 1));
    }
    m(i / c, i % c) = *v;
  }
  return m;
}

void RequireRosRotation(const Eigen::Matrix3d& R, const std::string& source, const char* key) {
  if (!IsRotation(R, kRotationTol)) {
    throw CalibrationError(source, key,
                           "expected a rotation matrix (orthonormal, det +1, to 1e-5)");
  }
}

}  // namespace

RosCameraInfo LoadRosCameraInfo(const std::string& path) {
  return ParseRosCameraInfo(ReadYamlFile(path), path);
}

RosCameraInfo ParseRosCameraInfo(const std::string& text, const std::string& path) {
  const YAML::Node root = ParseYaml(text, path);
  if (!root.IsMap()) {
    throw CalibrationError(
        path, "",
        "expected a ROS camera_info mapping (image_width, camera_matrix, ...), got " +
            Describe(root));
  }
  RosCameraInfo info;
  if (const YAML::Node name = root["camera_name"]; name && name.IsScalar())
    info.camera_name = name.Scalar();
  const int width = RosSize(root, path, "image_width");
  const int height = RosSize(root, path, "image_height");
  const Eigen::Matrix3d K = RosMatrix(root, path, "camera_matrix", 3, 3);
  RequireCameraMatrix(K, path, "camera_matrix");
  info.intrinsics = IntrinsicsFrom(K, width, height);

  std::string declared;
  if (const YAML::Node m = root["distortion_model"]; m) {
    if (!m.IsScalar() || m.Scalar().empty()) {
      throw CalibrationError(path, "distortion_model",
                             "expected plumb_bob, rational_polynomial, equidistant or "
                             "fisheye, got " +
                                 Describe(m));
    }
    declared = m.Scalar();
  }
  const Eigen::MatrixXd D = RosMatrix(root, path, "distortion_coefficients", 1, -1);
  const std::vector<double> d(D.data(), D.data() + D.size());
  const Lens lens = InterpretDistortion(d, declared, path, "distortion_coefficients");
  info.distortion_model = lens.model;
  info.intrinsics.distortion = lens.plumb_bob;
  info.fisheye = lens.fisheye;
  if (lens.inferred_fisheye)
    info.distortion_model_note = FisheyeNote(path + ": distortion_coefficients", declared);

  info.rectification = RosMatrix(root, path, "rectification_matrix", 3, 3);
  RequireRosRotation(info.rectification, path, "rectification_matrix");
  info.projection = RosMatrix(root, path, "projection_matrix", 3, 4);
  if (!(info.projection(0, 0) > 0 && info.projection(1, 1) > 0 && info.projection(2, 2) > 0)) {
    throw CalibrationError(path, "projection_matrix",
                           "expected a projection matrix with focal lengths > 0");
  }
  try {
    info.intrinsics.Validate();
  } catch (const std::invalid_argument& e) {
    throw CalibrationError(path, "camera_matrix", e.what());
  }
  return info;
}

StereoCalibration LoadRosStereoCalibration(const std::string& left_path,
                                           const std::string& right_path) {
  return RosStereoCalibrationFrom(LoadRosCameraInfo(left_path), LoadRosCameraInfo(right_path),
                                  left_path, right_path);
}

StereoCalibration RosStereoCalibrationFrom(const RosCameraInfo& l, const RosCameraInfo& r,
                                           const std::string& left_path,
                                           const std::string& right_path) {
  if (l.intrinsics.width_px != r.intrinsics.width_px ||
      l.intrinsics.height_px != r.intrinsics.height_px) {
    throw CalibrationError(
        right_path, "image_width",
        "expected the image size of " + left_path + " (" + std::to_string(l.intrinsics.width_px) +
            "x" + std::to_string(l.intrinsics.height_px) + "), got " +
            std::to_string(r.intrinsics.width_px) + "x" + std::to_string(r.intrinsics.height_px));
  }
  if (l.distortion_model != r.distortion_model) {
    throw CalibrationError(right_path, "distortion_coefficients",
                           std::string("expected the lens model of ") + left_path + " (" +
                               DistortionModelName(l.distortion_model) + "), got " +
                               DistortionModelName(r.distortion_model));
  }
  const Eigen::Matrix3d KN1 = l.projection.leftCols<3>(), KN2 = r.projection.leftCols<3>();
  if ((KN1 - KN2).cwiseAbs().maxCoeff() > 1e-6 * std::max(1.0, KN1.cwiseAbs().maxCoeff())) {
    throw CalibrationError(
        right_path, "projection_matrix",
        "expected the rectified camera of " + left_path +
            " (the same first three columns of projection_matrix), got different ones");
  }
  const Eigen::Vector3d t1 = KN1.inverse() * l.projection.col(3);
  const Eigen::Vector3d t2 = KN1.inverse() * r.projection.col(3);

  StereoCalibration c;
  c.left = l.intrinsics;
  c.right = r.intrinsics;
  c.distortion_model = l.distortion_model;
  c.left_fisheye = l.fisheye;
  c.right_fisheye = r.fisheye;
  for (const std::string* note : {&l.distortion_model_note, &r.distortion_model_note}) {
    if (!note->empty())
      c.distortion_model_note += (c.distortion_model_note.empty() ? "" : "; ") + *note;
  }
  // Fitted first: ROS writes 6 decimals, and R2^T of the rounded matrix would change |T| by ~1e-7.
  Eigen::Matrix3d R1, R2;
  try {
    R1 = FitToRotation(l.rectification);
    R2 = FitToRotation(r.rectification);
  } catch (const std::invalid_argument& e) {
    throw CalibrationError(left_path + " and " + right_path, "rectification_matrix", e.what());
  }
  c.R_CrCl = R2.transpose() * R1;
  c.p_CrCl = R2.transpose() * (t2 - t1);
  StereoRectification rect;
  rect.R1 = l.rectification;
  rect.R2 = r.rectification;
  rect.P1 = l.projection;
  rect.P2 = r.projection;
  if ((t2 - t1).head<2>().norm() == 0.0) {
    throw CalibrationError(
        right_path, "projection_matrix",
        "expected a baseline term in P[0][3] or P[1][3] (a right camera), got none");
  }
  rect.Q = DisparityToDepthMatrix(rect.P1, rect.P2);
  c.rectification = rect;
  try {
    c.Validate();
  } catch (const std::invalid_argument& e) {
    const auto [member, rest] = SplitField(e.what());
    const bool right_side = StartsWith(member, "right") || member == "rectification.R2" ||
                            member == "rectification.P2" || member == "p_CrCl";
    throw CalibrationError(right_side ? right_path : left_path, member, rest);
  }
  return c;
}

}  // namespace qs
